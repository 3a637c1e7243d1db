# The one list of library sources. The firmware library (CMakeLists.txt), the two
# Python extension modules (cmake/python.cmake) and the cross build all read it:
# there is no second source list to drift.
set(MSVCTL_SOURCES
    c_src/types.c
    c_src/linalg.c
    c_src/model.c
    c_src/alloc.c       # one unit: includes c_src/alloc/*.inc (see its header)
    c_src/ndob.c
    c_src/mpc.c
    c_src/ctrl.c
    c_src/plant.c
    c_src/nav.c
    c_src/navctl.c
)
# Public headers, in dependency order (the cffi cdef is generated from them in this order).
set(MSVCTL_PUBLIC_HEADERS
    include/msvctl/types.h
    include/msvctl/model.h
    include/msvctl/alloc.h
    include/msvctl/ndob.h
    include/msvctl/mpc.h
    include/msvctl/ctrl.h
    include/msvctl/plant.h
    include/msvctl/nav.h
    include/msvctl/navctl.h
    include/msvctl/msvctl.h
)
