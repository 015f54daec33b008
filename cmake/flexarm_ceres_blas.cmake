# Debian 12's exported Ceres target (a static libceres.a) lists, after the system LAPACK and BLAS
# (liblapack.so, libblas.so: the alternatives, OpenBLAS here), ATLAS's libf77blas and libatlas. When the
# link line's order puts ATLAS's BLAS before OpenBLAS (it does, once flexarm is split into per-area
# libraries and Ipopt also needs liblapack.so), ATLAS serves the BLAS calls of OpenBLAS's LAPACK and
# dgebal fails with "parameter number 3 had an illegal value" (Cli.RiccatiBadInputNamesTheKey). The
# system LAPACK/BLAS already provide every symbol Ceres needs: the ATLAS entries are dropped, so one BLAS
# serves the whole program. Used by the build and by the installed flexarmConfig.cmake.
if(TARGET Ceres::ceres)
  get_target_property(_flexarm_ceres_libs Ceres::ceres INTERFACE_LINK_LIBRARIES)
  if(_flexarm_ceres_libs)
    list(FILTER _flexarm_ceres_libs EXCLUDE REGEX "lib(f77blas|atlas)\\.")
    set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES "${_flexarm_ceres_libs}")
  endif()
  unset(_flexarm_ceres_libs)
endif()
