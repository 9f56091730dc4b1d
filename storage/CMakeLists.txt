# vantage_storage: the Store interfaces, the filesystem BlobStore, the data
# dir and the SQLite implementation (PostgreSQL later, as a sibling of
# sqlite/). Links vantage_common only: storage must not depend on the
# geometry stack.
add_library(vantage_storage STATIC
  job_queue.cc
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
