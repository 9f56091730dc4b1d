# vantage_storage: the Store interfaces, the filesystem BlobStore, the data
# dir and the SQLite implementation (PostgreSQL later, as a sibling of
# sqlite/). Links vantage_common only: storage must not depend on the
# geometry stack.
add_library(vantage_storage STATIC
  job_queue.cc
  paging.cc
  ids.cc
  blob_store.cc
  data_dir.cc
  sqlite/statement.cc
  sqlite/connection_pool.cc
  sqlite/schema.cc
  sqlite/scenes.cc
  sqlite/jobs.cc
  sqlite/queue.cc
  sqlite/events.cc
  sqlite/artifacts.cc
  sqlite/sqlite_store.cc
)
target_include_directories(vantage_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_storage PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_storage
  PUBLIC vantage_common absl::status absl::statusor fmt::fmt
  PRIVATE SQLite::SQLite3 OpenSSL::Crypto nlohmann_json::nlohmann_json)

# vantage_storage_postgres: the PostgreSQL Store (storage/postgres), for
# replicas sharing one database. libpqxx stays private: no header outside
# storage/postgres includes it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET GLOBAL libpqxx)
add_library(vantage_storage_postgres STATIC
  postgres/connection_pool.cc
  postgres/schema.cc
  postgres/scenes.cc
  postgres/jobs.cc
  postgres/queue.cc
  postgres/events.cc
  postgres/artifacts.cc
  postgres/change_feed.cc
  postgres/postgres_store.cc
)
target_include_directories(vantage_storage_postgres PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_storage_postgres PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_storage_postgres
  PUBLIC vantage_storage
  PRIVATE PkgConfig::PQXX Threads::Threads)

# vantage_storage_open: picks the backend from vantaged's --store URL
# (open_store.h).
add_library(vantage_storage_open STATIC open_store.cc)
target_include_directories(vantage_storage_open PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_storage_open PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_storage_open
  PUBLIC vantage_storage vantage_storage_postgres)
