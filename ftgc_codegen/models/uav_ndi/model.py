"""The UAV NDI baseline as a generated model (the law lives in ndi_model.py)."""

from .ndi_model import define

__all__ = ["define"]
