"""Verification cases, convergence tools, sweeps and the report builder. Imports ``core``;
``core`` never imports this package."""
