"""The evaluation protocol (docs/protocol.md), by concern: :mod:`.params` (every knob of the
protocol), :mod:`.rows` (which rows enter each set), :mod:`.alignment` (a projection aligned
by each method into latent rows), :mod:`.classification` (its classifiers and their fusion),
:mod:`.recognition` (Table I); beside them :mod:`.splits`, :mod:`.variants`, :mod:`.augment`,
:mod:`.latent` (the cached latent rows), :mod:`.fuse`, :mod:`.multi_source` and
:mod:`.classify` (the classifiers)."""
