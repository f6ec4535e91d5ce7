#include "wireframe.h"
/* placeholder */
