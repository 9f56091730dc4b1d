#include "core/reconstruct/target_mesh.h"
