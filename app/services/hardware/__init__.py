"""Serial bridge to the Control Lab firmware (real Arduino Due or virtual device)."""

from .service import HardwareService
from .session import DeviceError, DeviceSession

__all__ = ["DeviceError", "DeviceSession", "HardwareService"]
