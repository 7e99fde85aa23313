#include "controller/math/handeye.h"
