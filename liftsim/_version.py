"""The package's version, in a module of its own so that its modules can read it.

``liftsim/__init__.py`` imports the package's modules; a module that imported
the version from there would close an import circle.
"""

__version__ = "0.2.0"
