smarticles_add_test(field
  SOURCES test_primitives.cpp test_gradients.cpp test_operators.cpp test_curvature.cpp test_hessian.cpp test_restriction.cpp test_loader.cpp test_triangle_bvh.cpp
  LIBS smarticles::field)
