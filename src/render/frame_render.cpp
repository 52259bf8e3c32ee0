#include "electrodem/render/frame_render.hpp"
