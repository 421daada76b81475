lambert_add_module(formfactor
  SOURCES analytic.cpp quadrature.cpp patch_geometry.cpp estimators.cpp adaptive.cpp receiver.cpp hemisphere/polygon2.cpp hemisphere/bsp.cpp hemisphere/view.cpp hemisphere/entry_geometry.cpp hemisphere/candidates.cpp hemisphere/redistribution.cpp hemisphere/row.cpp hemisphere/row_alone.cpp shaft.cpp matrix.cpp matrix_market.cpp
  PUBLIC_DEPS lambert::meshing lambert::core Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb)
# The integrands call atan2 and sqrt in their innermost loops; nothing here reads errno, so the
# calls go straight to the maths (the same results, without errno's wrapper and checks).
target_compile_options(lambert_formfactor PRIVATE -fno-math-errno)
