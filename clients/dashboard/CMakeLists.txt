# The web dashboard (docs/dashboard.md): `npm ci` when package.json or the
# lock file changed, `npm run build` (tsc + vite) when a source changed, into
# clients/dashboard/dist, which vantaged serves with --http-static-dir and
# `cmake --install` puts in share/vantage/dashboard. Part of ALL, so
# `make build` builds it; -DVANTAGE_DASHBOARD=OFF builds without Node.js.
set(DASHBOARD_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# Vite 8 needs Node.js ^20.19 || >=22.12 (its package.json engines field).
set(VANTAGE_NODE_MIN 20.19.0)

find_program(VANTAGE_NODE node)
find_program(VANTAGE_NPM npm)
# Without a new enough Node.js the rest of vantage (the REST face too) still
# builds and tests: the dashboard and its two tests are left out with a loud
# warning, unless -DVANTAGE_DASHBOARD_REQUIRED=ON makes that an error.
option(VANTAGE_DASHBOARD_REQUIRED "Fail when the dashboard cannot be built" OFF)
if(VANTAGE_DASHBOARD_REQUIRED)
  set(_dashboard_missing FATAL_ERROR)
else()
  set(_dashboard_missing WARNING)
endif()
if(NOT VANTAGE_NODE OR NOT VANTAGE_NPM)
  message(${_dashboard_missing}
    "The dashboard needs Node.js >= ${VANTAGE_NODE_MIN} with npm (node: '${VANTAGE_NODE}', npm: '${VANTAGE_NPM}'). "
    "Install them (Debian 12's own nodejs is 18, too old for Vite 8: use the "
    "NodeSource nodejs 20 package, docs/dashboard.md). Building WITHOUT the dashboard and its tests.")
  return()
endif()
execute_process(COMMAND ${VANTAGE_NODE} --version OUTPUT_VARIABLE _node_version
                OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _node_rc)
string(REGEX REPLACE "^v" "" _node_version "${_node_version}")
if(NOT _node_rc EQUAL 0 OR _node_version VERSION_LESS VANTAGE_NODE_MIN)
  message(${_dashboard_missing}
    "The dashboard needs Node.js >= ${VANTAGE_NODE_MIN}; ${VANTAGE_NODE} is '${_node_version}' "
    "(docs/dashboard.md). Building WITHOUT the dashboard and its tests.")
  return()
endif()

file(GLOB_RECURSE DASHBOARD_SOURCES CONFIGURE_DEPENDS
  ${DASHBOARD_DIR}/src/*.ts ${DASHBOARD_DIR}/src/*.css ${DASHBOARD_DIR}/src/*.json)
set(DASHBOARD_CI_STAMP ${CMAKE_CURRENT_BINARY_DIR}/npm-ci.stamp)
set(DASHBOARD_BUILD_STAMP ${CMAKE_CURRENT_BINARY_DIR}/npm-build.stamp)

# npm ci deletes and refills node_modules from the lock file only (never
# changes it); --no-audit/--no-fund: no requests beyond the packages.
add_custom_command(OUTPUT ${DASHBOARD_CI_STAMP}
  COMMAND ${VANTAGE_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${DASHBOARD_CI_STAMP}
  DEPENDS ${DASHBOARD_DIR}/package.json ${DASHBOARD_DIR}/package-lock.json
  WORKING_DIRECTORY ${DASHBOARD_DIR}
  COMMENT "dashboard: npm ci"
  VERBATIM USES_TERMINAL)
add_custom_command(OUTPUT ${DASHBOARD_BUILD_STAMP}
  COMMAND ${VANTAGE_NPM} run --silent build
  COMMAND ${CMAKE_COMMAND} -E touch ${DASHBOARD_BUILD_STAMP}
  DEPENDS ${DASHBOARD_CI_STAMP} ${DASHBOARD_SOURCES} ${DASHBOARD_DIR}/index.html
          ${DASHBOARD_DIR}/vite.config.ts ${DASHBOARD_DIR}/tsconfig.json
  WORKING_DIRECTORY ${DASHBOARD_DIR}
  COMMENT "dashboard: tsc + vite build -> clients/dashboard/dist"
  VERBATIM USES_TERMINAL)
add_custom_target(dashboard ALL DEPENDS ${DASHBOARD_BUILD_STAMP})

include(GNUInstallDirs)
install(DIRECTORY ${DASHBOARD_DIR}/dist/ DESTINATION ${VANTAGE_DASHBOARD_INSTALL_DIR})

# Unit tests (Vitest, no browser): ~6 s.
add_test(NAME dashboard.unit COMMAND ${VANTAGE_NPM} test --silent WORKING_DIRECTORY ${DASHBOARD_DIR})
set_tests_properties(dashboard.unit PROPERTIES LABELS unit TIMEOUT 120)

# Browser test (issue 11 acceptance): Playwright (playwright-core) drives
# Debian's Chromium headless against a real vantaged serving dist/.
find_program(VANTAGE_CHROMIUM NAMES chromium chromium-browser PATHS /usr/bin)
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/server/http)
  # The REST face (issue 11, server/http/) serves the app; without it there
  # is nothing to drive.
  message(STATUS "server/http/ (the REST face) is not in this tree: dashboard.browser is not registered")
elseif(VANTAGE_CHROMIUM)
  add_test(NAME dashboard.browser
    COMMAND ${VANTAGE_NODE} ${DASHBOARD_DIR}/tests/browser/dashboard.browser.mjs
      --vantaged $<TARGET_FILE:vantaged>
      --dist ${DASHBOARD_DIR}/dist
      --chromium ${VANTAGE_CHROMIUM}
      --data ${PROJECT_SOURCE_DIR}/../shared/data
      --demo-waypoints ${PROJECT_SOURCE_DIR}/data/demo/delft_roof_waypoints.csv
      --artifacts ${CMAKE_BINARY_DIR}/dashboard-test-artifacts
    WORKING_DIRECTORY ${DASHBOARD_DIR})
  set_tests_properties(dashboard.browser PROPERTIES LABELS integration TIMEOUT 180)
else()
  message(STATUS "chromium not found: dashboard.browser is not registered (scripts/install-deps installs it)")
endif()
