"""Live-experiment layer: Arduino Due firmware core, serial protocol, virtual device."""
