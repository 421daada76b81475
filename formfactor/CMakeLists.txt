lambert_add_module(formfactor
  SOURCES analytic.cpp quadrature.cpp estimators.cpp adaptive.cpp receiver.cpp hemisphere.cpp shaft.cpp matrix.cpp matrix_market.cpp
  PUBLIC_DEPS lambert::meshing lambert::core Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb)
