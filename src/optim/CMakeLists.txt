hierslam_add_layer(optim adam.cpp)
target_link_libraries(hierslam_optim PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
# The Adam loop's square root without errno (its argument is never negative): with errno, GCC
# keeps a branch per entry and the loop scalar. The results are the same bits.
target_compile_options(hierslam_optim PRIVATE -fno-math-errno)
