"""The glue between Snakemake's rules and the library: one function per workflow step, which
reads the step's inputs, calls the library and writes its outputs.

One module per rule file of workflow/rules/ (:mod:`.data`, :mod:`.features`,
:mod:`.recognition`, :mod:`.transfer`, :mod:`.curve`, :mod:`.multi_source`, :mod:`.tables`,
:mod:`.figures`, :mod:`.archive`, :mod:`.bench`), their shared helpers in :mod:`.common`.
workflow/scripts/<rule>.py only unpack ``snakemake`` and call one of these, so every step can
also be run (and tested) without Snakemake.
"""
