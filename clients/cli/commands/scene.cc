#include "clients/cli/commands/scene.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>

#include "clients/cli/call.h"
#include "clients/cli/output.h"
#include "clients/cli/paging.h"
#include "clients/cli/params.h"
#include "clients/cli/progress.h"
#include "clients/cli/sha256.h"
#include "vantage/v1/scene.grpc.pb.h"
#include "vantage/v1/server.grpc.pb.h"

namespace vantage::cli {
namespace {

namespace v1 = ::vantage::v1;

// Below the server's 1 MiB chunk limit; ServerInfo may lower it.
constexpr int64_t kUploadChunkBytes = 256 * 1024;
// A lost reply after the finish message is retried with the same
// idempotency key, which returns the scene stored the first time.
constexpr int kUploadAttempts = 3;

// "city-model": the CLI has always spelled kinds with '-'.
std::string KindName(v1::SceneKind kind) {
  std::string name = Choice(kind);
  for (char& c : name) {
    if (c == '_') c = '-';
  }
  return name.empty() ? "unknown" : name;
}

std::string KindChoices() {
  std::string out = Choices<v1::SceneKind>();
  for (char& c : out) {
    if (c == '_') c = '-';
  }
  return out;
}

void PrintScene(const v1::Scene& s) {
  fmt::print("{}  {:<12} {:<10} {:<11} {:>10}  {}\n", s.id(),
             KindName(s.kind()), s.format(), s.crs(),
             HumanBytes(static_cast<double>(s.size_bytes())), s.name());
}

// 128 random bits: unique per invocation, so that only this invocation's
// own retries share it.
std::string RandomIdempotencyKey() {
  std::random_device rd;
  std::string key = "cli-";
  for (int i = 0; i < 4; ++i) key += fmt::format("{:08x}", rd());
  return key;
}

struct UploadOptions {
  std::string kind;
  std::string crs;
  std::string name;
  std::string format;
  std::string file;
  std::string idempotency_key;
};

struct UploadAttempt {
  grpc::Status status;
  // A failure reading the file.
  absl::Status local;
  // The finish message went out: a failure after it may be a lost reply.
  bool finish_sent = false;
};

// One UploadScene stream: metadata, the file in chunks with a running
// SHA-256, finish, half-close. Idle deadline, like downloads: a large upload
// is not cut off, a stalled one is.
UploadAttempt UploadOnce(Context& ctx, v1::SceneService::Stub& stub,
                         const v1::SceneMetadata& metadata,
                         const std::string& path, int64_t size,
                         int64_t chunk_bytes, v1::Scene* scene) {
  UploadAttempt result;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    result.local = absl::NotFoundError(
        fmt::format("cannot open {}: {}", path, std::strerror(errno)));
    return result;
  }
  grpc::ClientContext call;
  IdleWatchdog watchdog(&call, ctx.timeout());
  TransferProgress progress("upload " + metadata.name(), size,
                            StderrIsTerminal() && !ctx.json());
  auto writer = stub.UploadScene(&call, scene);
  v1::UploadSceneRequest req;
  *req.mutable_metadata() = metadata;
  bool ok = writer->Write(req);
  watchdog.Touch();
  Sha256 sha;
  std::string buf(static_cast<size_t>(chunk_bytes), '\0');
  int64_t offset = 0;
  while (ok) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto n = static_cast<size_t>(in.gcount());
    if (n == 0) break;
    const std::string_view data(buf.data(), n);
    sha.Update(data);
    auto* chunk = req.mutable_chunk();
    chunk->set_offset(offset);
    chunk->set_data(data.data(), data.size());
    ok = writer->Write(req);
    watchdog.Touch();
    offset += static_cast<int64_t>(n);
    progress.Update(offset);
  }
  if (in.bad()) {
    result.local = absl::InternalError(
        fmt::format("cannot read {}: {}", path, std::strerror(errno)));
    call.TryCancel();
  } else if (ok) {
    auto* finish = req.mutable_finish();
    finish->set_total_bytes(offset);
    finish->set_sha256(sha.HexDigest());
    result.finish_sent = writer->Write(req);
    watchdog.Touch();
  }
  writer->WritesDone();
  // The server now validates the whole scene (queued behind others under
  // its memory budget) before it answers: that silence is work, so it gets
  // ten times the idle limit, at least 10 minutes.
  watchdog.SetIdle(std::max<std::chrono::milliseconds>(
      10 * ctx.timeout(), std::chrono::minutes(10)));
  result.status = watchdog.Explain(writer->Finish());
  progress.Done();
  return result;
}

int SceneUpload(Context& ctx, const UploadOptions& o) {
  const auto kind = ParseChoice<v1::SceneKind>(o.kind);
  if (!kind) {
    return ctx.Usage(fmt::format("--kind must be one of {}, got '{}'",
                                 KindChoices(), o.kind));
  }
  std::error_code ec;
  const auto size = std::filesystem::file_size(o.file, ec);
  if (ec) {
    return ctx.FailLocal(absl::NotFoundError(
        fmt::format("cannot open {}: {}", o.file, ec.message())));
  }
  const std::string file_name =
      std::filesystem::path(o.file).filename().string();

  // The server's limits, so that an oversized file fails before it is sent
  // (an older server without ServerService is simply not asked).
  int64_t chunk_bytes = kUploadChunkBytes;
  {
    auto server = v1::ServerService::NewStub(ctx.channel());
    v1::ServerInfo info;
    const auto st =
        CallUnary(ctx, *server, &v1::ServerService::Stub::GetServerInfo,
                  v1::GetServerInfoRequest(), &info);
    if (st.error_code() == grpc::StatusCode::UNAVAILABLE ||
        st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
      return ctx.Fail(st);
    }
    const auto& limits = info.limits();
    if (st.ok() && limits.max_upload_bytes() > 0 &&
        static_cast<int64_t>(size) > limits.max_upload_bytes()) {
      return ctx.FailLocal(absl::ResourceExhaustedError(fmt::format(
          "{} is {}, the server takes at most {} (--max-upload-mb)", o.file,
          HumanBytes(static_cast<double>(size)),
          HumanBytes(static_cast<double>(limits.max_upload_bytes())))));
    }
    if (st.ok() && limits.max_chunk_bytes() > 0) {
      chunk_bytes = std::min(chunk_bytes, limits.max_chunk_bytes());
    }
  }

  v1::SceneMetadata md;
  md.set_name(o.name.empty() ? file_name : o.name);
  md.set_kind(*kind);
  md.set_format(o.format);
  md.set_crs(o.crs);
  md.set_file_name(file_name);
  md.set_idempotency_key(o.idempotency_key.empty() ? RandomIdempotencyKey()
                                                   : o.idempotency_key);
  auto stub = v1::SceneService::NewStub(ctx.channel());
  v1::Scene scene;
  UploadAttempt attempt;
  for (int i = 1; i <= kUploadAttempts; ++i) {
    scene.Clear();
    attempt = UploadOnce(ctx, *stub, md, o.file, static_cast<int64_t>(size),
                         chunk_bytes, &scene);
    if (!attempt.local.ok()) return ctx.FailLocal(attempt.local);
    if (attempt.status.ok()) break;
    if (attempt.status.error_code() != grpc::StatusCode::UNAVAILABLE ||
        !attempt.finish_sent || i == kUploadAttempts) {
      break;
    }
    ctx.Note(
        fmt::format("connection lost after the upload ({}); asking "
                    "again with idempotency key {}",
                    attempt.status.error_message(), md.idempotency_key()));
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  if (!attempt.status.ok()) {
    const int rc = ctx.Fail(attempt.status);
    if (rc == kExitUnavailable) {
      ctx.Note(
          "to resume without storing the scene twice, run the same "
          "command with --idempotency-key " +
          md.idempotency_key());
    }
    return rc;
  }
  if (ctx.json()) {
    PrintJson(scene);
    return kExitOk;
  }
  const auto& b = scene.stats().bbox();
  fmt::print(
      "uploaded {} '{}': {} {}, {}, {} elements, bbox [{:.2f} {:.2f} {:.2f}] "
      "- [{:.2f} {:.2f} {:.2f}]\n",
      KindName(scene.kind()), scene.name(), scene.format(), scene.crs(),
      HumanBytes(static_cast<double>(scene.size_bytes())),
      scene.stats().element_count(), b.min().x(), b.min().y(), b.min().z(),
      b.max().x(), b.max().y(), b.max().z());
  fmt::print("{}\n", scene.id());
  return kExitOk;
}

int SceneList(Context& ctx, int page_size) {
  auto stub = v1::SceneService::NewStub(ctx.channel());
  nlohmann::json all = nlohmann::json::array();
  const auto st = ForEachPage<v1::ListScenesResponse>(
      [&](const std::string& token, v1::ListScenesResponse* resp) {
        v1::ListScenesRequest req;
        req.set_page_size(page_size);
        req.set_page_token(token);
        return CallUnary(ctx, *stub, &v1::SceneService::Stub::ListScenes, req,
                         resp);
      },
      [&](const v1::ListScenesResponse& resp) {
        for (const auto& s : resp.scenes()) {
          if (ctx.json()) {
            all.push_back(ToJsonValue(s));
          } else {
            PrintScene(s);
          }
        }
      });
  if (!st.ok()) return ctx.Fail(st);
  if (ctx.json()) PrintJson(all);
  return kExitOk;
}

int SceneGet(Context& ctx, const std::string& id) {
  auto stub = v1::SceneService::NewStub(ctx.channel());
  v1::GetSceneRequest req;
  req.set_scene_id(id);
  return RunUnary(ctx, *stub, &v1::SceneService::Stub::GetScene, req,
                  [](const v1::Scene& s) {
                    PrintScene(s);
                    for (const auto& [name, count] : s.stats().counts()) {
                      fmt::print("  {}: {}\n", name, count);
                    }
                  });
}

int SceneDelete(Context& ctx, const std::string& id) {
  auto stub = v1::SceneService::NewStub(ctx.channel());
  v1::DeleteSceneRequest req;
  req.set_scene_id(id);
  v1::DeleteSceneResponse resp;
  const auto st =
      CallUnary(ctx, *stub, &v1::SceneService::Stub::DeleteScene, req, &resp);
  if (!st.ok()) return ctx.Fail(st);
  if (ctx.json()) {
    PrintJson(nlohmann::json{{"scene_id", id}, {"deleted", true}});
  } else {
    fmt::print("deleted {}\n", id);
  }
  return kExitOk;
}

}  // namespace

void AddSceneCommands(CLI::App& app, Context& ctx, Command* command) {
  auto* scene = app.add_subcommand("scene", "upload and manage scenes");
  scene->require_subcommand(1);

  auto up = std::make_shared<UploadOptions>();
  auto* upload = scene->add_subcommand(
      "upload",
      "upload and validate a scene file (progress bar on a terminal); prints "
      "its id last");
  upload
      ->add_option("--kind", up->kind,
                   KindChoices() +
                       " (cameras: the CSV/TXT camera poses of a prior "
                       "flight, id,x,y,z,omega,phi,kappa or yaw,pitch,roll)")
      ->required();
  upload
      ->add_option("--crs", up->crs,
                   "CRS of the coordinates: EPSG:CODE, or LOCAL; refused "
                   "if it contradicts the CRS the file states")
      ->required();
  upload->add_option("--name", up->name, "scene name (default: file name)");
  upload->add_option("--format", up->format,
                     "csv, geojson, cityjson, las, laz, ply, pcd, obj, txt "
                     "(cameras), ... (default: inferred from the name and "
                     "content)");
  upload->add_option("--idempotency-key", up->idempotency_key,
                     "reuse a key to retry an upload whose answer was lost "
                     "without storing it twice (default: random)");
  upload->add_option("FILE", up->file, "the scene file to upload")->required();
  upload->callback([&ctx, command, up] {
    *command = [&ctx, up] { return SceneUpload(ctx, *up); };
  });

  auto page_size = std::make_shared<int>(100);
  auto* list = scene->add_subcommand("list", "list scenes, newest first");
  list->add_option("--page-size", *page_size,
                   "scenes per request (all pages are read)")
      ->capture_default_str();
  list->callback([&ctx, command, page_size] {
    *command = [&ctx, page_size] { return SceneList(ctx, *page_size); };
  });

  auto id = std::make_shared<std::string>();
  auto* get = scene->add_subcommand("get", "show a scene and its counts");
  get->add_option("ID", *id, "scene id (scn-...)")->required();
  get->callback([&ctx, command, id] {
    *command = [&ctx, id] { return SceneGet(ctx, *id); };
  });

  auto* del =
      scene->add_subcommand("delete", "delete a scene no active job uses");
  del->add_option("ID", *id, "scene id (scn-...)")->required();
  del->callback([&ctx, command, id] {
    *command = [&ctx, id] { return SceneDelete(ctx, *id); };
  });
}

}  // namespace vantage::cli
