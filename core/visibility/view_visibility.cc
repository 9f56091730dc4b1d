#include "core/visibility/view_visibility.h"

// Implemented by the issue-9 part that owns this file.
