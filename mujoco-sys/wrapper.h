#include <mujoco/mujoco.h>
#include "shim/guard.h"
