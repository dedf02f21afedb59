comac_add_layer(comac_tensor DEPS Eigen3::Eigen OpenMP::OpenMP_CXX Threads::Threads)
