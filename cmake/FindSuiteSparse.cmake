# Finds the parts of SuiteSparse fixlag uses (Debian's libsuitesparse-dev ships
# no CMake config for them) and defines SuiteSparse::CHOLMOD and SuiteSparse::CCOLAMD.
find_path(SuiteSparse_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_CHOLMOD_LIBRARY cholmod)
find_library(SuiteSparse_CCOLAMD_LIBRARY ccolamd)
find_library(SuiteSparse_CONFIG_LIBRARY suitesparseconfig)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(SuiteSparse REQUIRED_VARS
  SuiteSparse_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY SuiteSparse_CCOLAMD_LIBRARY SuiteSparse_CONFIG_LIBRARY)
if(SuiteSparse_FOUND)
  if(NOT TARGET SuiteSparse::Config)
    add_library(SuiteSparse::Config UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::Config PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_CONFIG_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}")
  endif()
  if(NOT TARGET SuiteSparse::CHOLMOD)
    add_library(SuiteSparse::CHOLMOD UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::CHOLMOD PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_CHOLMOD_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}"
      INTERFACE_LINK_LIBRARIES SuiteSparse::Config)
  endif()
  if(NOT TARGET SuiteSparse::CCOLAMD)
    add_library(SuiteSparse::CCOLAMD UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::CCOLAMD PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_CCOLAMD_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}"
      INTERFACE_LINK_LIBRARIES SuiteSparse::Config)
  endif()
endif()
mark_as_advanced(SuiteSparse_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY
                 SuiteSparse_CCOLAMD_LIBRARY SuiteSparse_CONFIG_LIBRARY)
