#include "tests/support/view_oracle.h"
