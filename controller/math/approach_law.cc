#include "controller/math/approach_law.h"
