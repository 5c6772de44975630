"""One-shot path planning with a fully convolutional network (Kulvicius et al., arXiv 2004.00568)."""

__version__ = "0.1.0"
