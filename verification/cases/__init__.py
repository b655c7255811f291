"""One verification case per module; each registers itself with ``verification.case.register``."""
