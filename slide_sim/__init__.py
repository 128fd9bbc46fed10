"""slide_sim: a body sliding along an elastic cable (zipline), after Kozar & Toric Malic (2014)."""

__version__ = '0.1.0'
