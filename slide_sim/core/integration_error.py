"""The error of a step that could not be completed (``Simulator``, ``FleetSimulator``)."""


class IntegrationError(RuntimeError):
    """A step could not be completed; the simulator keeps the last good state."""
