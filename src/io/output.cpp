#include "electrodem/io/output.hpp"
