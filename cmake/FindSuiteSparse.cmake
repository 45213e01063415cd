# Finds SuiteSparse's CHOLMOD and the libraries it needs (SuiteSparse 5.x
# ships no CMake configuration). Defines SuiteSparse::CHOLMOD.
include(FindPackageHandleStandardArgs)

find_path(SuiteSparse_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_CHOLMOD_LIBRARY cholmod)
find_library(SuiteSparse_CONFIG_LIBRARY suitesparseconfig)
find_library(SuiteSparse_AMD_LIBRARY amd)
find_library(SuiteSparse_CAMD_LIBRARY camd)
find_library(SuiteSparse_COLAMD_LIBRARY colamd)
find_library(SuiteSparse_CCOLAMD_LIBRARY ccolamd)
find_package(BLAS QUIET)
find_package(LAPACK QUIET)

find_package_handle_standard_args(SuiteSparse
  REQUIRED_VARS SuiteSparse_CHOLMOD_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY
                SuiteSparse_CONFIG_LIBRARY SuiteSparse_AMD_LIBRARY
                SuiteSparse_COLAMD_LIBRARY)

if(SuiteSparse_FOUND AND NOT TARGET SuiteSparse::CHOLMOD)
  add_library(SuiteSparse::CHOLMOD UNKNOWN IMPORTED)
  set(_ss_deps ${SuiteSparse_AMD_LIBRARY} ${SuiteSparse_COLAMD_LIBRARY}
               ${SuiteSparse_CONFIG_LIBRARY})
  if(SuiteSparse_CAMD_LIBRARY)
    list(APPEND _ss_deps ${SuiteSparse_CAMD_LIBRARY})
  endif()
  if(SuiteSparse_CCOLAMD_LIBRARY)
    list(APPEND _ss_deps ${SuiteSparse_CCOLAMD_LIBRARY})
  endif()
  if(LAPACK_FOUND)
    list(APPEND _ss_deps ${LAPACK_LIBRARIES})
  endif()
  if(BLAS_FOUND)
    list(APPEND _ss_deps ${BLAS_LIBRARIES})
  endif()
  set_target_properties(SuiteSparse::CHOLMOD PROPERTIES
    IMPORTED_LOCATION "${SuiteSparse_CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_CHOLMOD_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${_ss_deps}")
endif()
mark_as_advanced(SuiteSparse_CHOLMOD_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY
  SuiteSparse_CONFIG_LIBRARY SuiteSparse_AMD_LIBRARY SuiteSparse_CAMD_LIBRARY
  SuiteSparse_COLAMD_LIBRARY SuiteSparse_CCOLAMD_LIBRARY)
