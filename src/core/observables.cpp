#include "electrodem/sim/observables.hpp"
