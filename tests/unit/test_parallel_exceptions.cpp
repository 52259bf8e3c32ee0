// An exception thrown in an OpenMP region (a failed allocation while a list is built in
// parallel) reaches the caller after the region instead of terminating the process.
#include "electrodem/core/parallel_exceptions.hpp"

#include <gtest/gtest.h>

#include <new>
#include <omp.h>
#include <vector>

using namespace electrodem;

TEST(ParallelExceptions, TheFirstExceptionOfAnyThreadIsRethrownAfterTheRegion) {
  omp_set_num_threads(2);
  ParallelExceptions guard;
  std::vector<int> done(1000, 0);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < 1000; ++i)
    guard.run([&] {
      if (i == 700) throw std::bad_alloc();
      done[static_cast<std::size_t>(i)] = 1;
    });
  EXPECT_THROW(guard.rethrow(), std::bad_alloc);
  EXPECT_EQ(done[700], 0);
}

TEST(ParallelExceptions, NothingIsThrownWhenNoIterationFailed) {
  ParallelExceptions guard;
  int sum = 0;
#pragma omp parallel for reduction(+ : sum)
  for (int i = 0; i < 100; ++i) guard.run([&] { sum += i; });
  EXPECT_NO_THROW(guard.rethrow());
  EXPECT_EQ(sum, 4950);
}
