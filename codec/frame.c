#include "wireframe.h"
/* placeholder until implemented */
