# vantage_storage: the Store interface, the filesystem BlobStore and the
# SQLite implementation (PostgreSQL later, as a sibling of sqlite/).
add_library(vantage_storage STATIC
  store.cc
  ids.cc
  blob_store.cc
  sqlite/sqlite_store.cc
)
target_include_directories(vantage_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_storage PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_storage
  PUBLIC absl::status absl::statusor fmt::fmt
  PRIVATE vantage_core SQLite::SQLite3 OpenSSL::Crypto nlohmann_json::nlohmann_json)
