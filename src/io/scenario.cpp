#include "electrodem/io/scenario.hpp"
