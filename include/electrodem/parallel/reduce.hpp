#pragma once
// Reductions whose result is bitwise the same for any rank count and any distribution of
// the particles over the ranks.
#include <mpi.h>

#include "electrodem/core/exact_sum.hpp"

#include <span>

namespace electrodem::parallel {

/// Every rank's sums[k] becomes the sum over all ranks of sums[k] (core/exact_sum.hpp):
/// bitwise the same for any rank count, distribution and order. One MPI_Allreduce of
/// ExactSum::kPacked integers per sum, no gather. Collective.
void allreduce(MPI_Comm comm, std::span<ExactSum> sums);

/// The exact sum of every rank's values, rounded once, on every rank. Collective.
double exactSum(MPI_Comm comm, std::span<const double> values);

/// The largest of values over every rank (-inf when there are none), in the IEEE total
/// order: +0 above -0, so the sign of a zero maximum does not depend on the distribution,
/// and any NaN present wins. Collective.
double globalMax(MPI_Comm comm, std::span<const double> values);

} // namespace electrodem::parallel
