#include "controller/math/homography.h"
