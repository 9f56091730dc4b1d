#include "core/reconstruct/inflated_model.h"
