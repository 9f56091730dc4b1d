#pragma once

// `vantage job types [TYPE]`: every job type's scene roles and params, as
// the server describes them (DescribeJobTypes).

#include <string>

#include "clients/cli/context.h"

namespace vantage::cli {

// Prints all job types, or only `only` (usage error if the server has no
// such type); JSON with --json. Returns the exit code.
int JobTypes(Context& ctx, const std::string& only);

}  // namespace vantage::cli
