"""Controllers: one module each, all implementing :class:`ffsr.interfaces.Controller`; declared in registry.py."""
