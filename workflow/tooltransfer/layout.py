"""The former name of :mod:`tooltransfer.vocabulary`: ``tooltransfer.layout`` is that module."""

import sys

from . import vocabulary

sys.modules[__name__] = vocabulary
