"""C code from rvd's CasADi Functions: the one place that writes C.

:mod:`rvd.codegen.build` turns a Function into self-contained C (CasADi's code generator),
compiles it to a shared library with the system C compiler and loads it back as a
``casadi.Function`` (``casadi.external``) that gives the same numbers, faster; libraries are
cached on disk by the hash of their C source and compiler flags.
"""
