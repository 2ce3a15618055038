"""tooltransfer: cross-tool and cross-behavior perceptual knowledge transfer (Tatiya et al.)."""

__version__ = "0.1.0"
