#include "controller/math/kinematics.h"
