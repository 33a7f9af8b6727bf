#include "checkpoint.h"

#include <openssl/evp.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/policy/action_encoding.h"

namespace sail::policy::detail {
namespace {

using nlohmann::json;

json VectorJson(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}
Eigen::VectorXd JsonVector(const json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

json ActJson(const ActSettings& a) {
  return {{"hidden_dim", a.hidden_dim},
          {"heads", a.heads},
          {"encoder_layers", a.encoder_layers},
          {"decoder_layers", a.decoder_layers},
          {"feedforward_dim", a.feedforward_dim},
          {"latent_dim", a.latent_dim},
          {"dropout", a.dropout},
          {"kl_weight", a.kl_weight}};
}

ActSettings JsonAct(const json& j) {
  ActSettings a;
  j.at("hidden_dim").get_to(a.hidden_dim);
  j.at("heads").get_to(a.heads);
  j.at("encoder_layers").get_to(a.encoder_layers);
  j.at("decoder_layers").get_to(a.decoder_layers);
  j.at("feedforward_dim").get_to(a.feedforward_dim);
  j.at("latent_dim").get_to(a.latent_dim);
  j.at("dropout").get_to(a.dropout);
  j.at("kl_weight").get_to(a.kl_weight);
  return a;
}

json ConfigJson(const PolicyConfig& c) {
  json j = {{"backbone", EnumName(c.backbone)},
            {"obs_keys", c.obs_keys},
            {"cameras", c.cameras},
            {"crop_fraction", c.crop_fraction},
            {"image_feature_dim", c.image_feature_dim},
            {"obs_horizon", c.obs_horizon},
            {"pred_horizon", c.pred_horizon},
            {"cond_horizon", c.cond_horizon},
            {"action_source", EnumName(c.action_source)},
            {"action_positions", EnumName(c.action_positions)},
            {"awe_error_m", c.awe_error_m},
            {"normalizer_min_range", c.normalizer_min_range},
            {"down_dims", c.down_dims},
            {"kernel_size", c.kernel_size},
            {"group_norm_groups", c.group_norm_groups},
            {"step_embed_dim", c.step_embed_dim},
            {"p_cond", c.p_cond},
            {"condition_input", EnumName(c.condition_input)},
            {"critical_head", c.critical_head},
            {"critical_labels", EnumName(c.critical_labels)},
            {"gripper_event_window", c.gripper_event_window},
            {"train_diffusion_steps", c.train_diffusion_steps},
            {"inference_steps", c.inference_steps},
            {"batch_size", c.batch_size},
            {"train_steps", c.train_steps},
            {"learning_rate", c.learning_rate},
            {"weight_decay", c.weight_decay},
            {"adam_betas", c.adam_betas},
            {"warmup_steps", c.warmup_steps},
            {"critical_loss_weight", c.critical_loss_weight},
            {"ema_power", c.ema_power},
            {"ema_max_decay", c.ema_max_decay},
            {"val_fraction", c.val_fraction},
            {"val_every", c.val_every},
            {"val_windows", c.val_windows},
            {"log_every", c.log_every},
            {"checkpoint_every", c.checkpoint_every},
            {"seed", c.seed},
            {"threads", c.threads}};
  if (c.backbone == Backbone::kAct) j["act"] = ActJson(c.act);
  return j;
}

PolicyConfig JsonConfig(const json& j) {
  PolicyConfig c;
  // Checkpoints written before ACT existed are diffusion policies.
  c.backbone = ParseEnum<Backbone>(j.value("backbone", "diffusion"));
  if (c.backbone == Backbone::kAct) c.act = JsonAct(j.at("act"));
  j.at("obs_keys").get_to(c.obs_keys);
  j.at("cameras").get_to(c.cameras);
  j.at("crop_fraction").get_to(c.crop_fraction);
  j.at("image_feature_dim").get_to(c.image_feature_dim);
  j.at("obs_horizon").get_to(c.obs_horizon);
  j.at("pred_horizon").get_to(c.pred_horizon);
  j.at("cond_horizon").get_to(c.cond_horizon);
  c.action_source = ParseEnum<ActionSource>(j.at("action_source").get<std::string>());
  // Checkpoints written before the option existed predict world positions.
  c.action_positions = ParseEnum<ActionPositions>(j.value("action_positions", "world"));
  c.awe_error_m = j.value("awe_error_m", c.awe_error_m);  // older checkpoints: the default
  j.at("normalizer_min_range").get_to(c.normalizer_min_range);
  j.at("down_dims").get_to(c.down_dims);
  j.at("kernel_size").get_to(c.kernel_size);
  j.at("group_norm_groups").get_to(c.group_norm_groups);
  j.at("step_embed_dim").get_to(c.step_embed_dim);
  j.at("p_cond").get_to(c.p_cond);
  // Checkpoints written before the option existed condition through FiLM only.
  c.condition_input = ParseEnum<ConditionInput>(j.value("condition_input", "global"));
  j.at("critical_head").get_to(c.critical_head);
  c.critical_labels = ParseEnum<CriticalLabels>(j.at("critical_labels").get<std::string>());
  j.at("gripper_event_window").get_to(c.gripper_event_window);
  j.at("train_diffusion_steps").get_to(c.train_diffusion_steps);
  j.at("inference_steps").get_to(c.inference_steps);
  j.at("batch_size").get_to(c.batch_size);
  j.at("train_steps").get_to(c.train_steps);
  j.at("learning_rate").get_to(c.learning_rate);
  j.at("weight_decay").get_to(c.weight_decay);
  j.at("warmup_steps").get_to(c.warmup_steps);
  j.at("ema_power").get_to(c.ema_power);
  j.at("val_fraction").get_to(c.val_fraction);
  j.at("val_every").get_to(c.val_every);
  // Checkpoints written before these were configurable: the values they were trained with.
  c.adam_betas = j.value("adam_betas", c.adam_betas);
  c.critical_loss_weight = j.value("critical_loss_weight", c.critical_loss_weight);
  c.ema_max_decay = j.value("ema_max_decay", c.ema_max_decay);
  c.val_windows = j.value("val_windows", c.val_windows);
  c.log_every = j.value("log_every", c.log_every);
  j.at("checkpoint_every").get_to(c.checkpoint_every);
  j.at("seed").get_to(c.seed);
  j.at("threads").get_to(c.threads);
  return c;
}

json LayoutJson(const PolicyLayout& l) {
  return {{"task", l.task},
          {"world", l.world},
          {"obs_keys", l.obs_keys},
          {"obs_key_dims", l.obs_key_dims},
          {"obs_dim", l.obs_dim},
          {"action_dim", l.action_dim},
          {"cameras", l.cameras},
          {"image_height_px", l.image_height_px},
          {"image_width_px", l.image_width_px},
          {"action_source", EnumName(l.action_source)},
          {"gripper_levels_m", l.gripper_levels_m}};
}

PolicyLayout JsonLayout(const json& j) {
  PolicyLayout l;
  j.at("task").get_to(l.task);
  j.at("world").get_to(l.world);
  j.at("obs_keys").get_to(l.obs_keys);
  j.at("obs_key_dims").get_to(l.obs_key_dims);
  j.at("obs_dim").get_to(l.obs_dim);
  j.at("action_dim").get_to(l.action_dim);
  j.at("cameras").get_to(l.cameras);
  j.at("image_height_px").get_to(l.image_height_px);
  j.at("image_width_px").get_to(l.image_width_px);
  l.action_source = ParseEnum<ActionSource>(j.at("action_source").get<std::string>());
  // Optional: checkpoints written before the levels were recorded have none.
  if (j.contains("gripper_levels_m")) j.at("gripper_levels_m").get_to(l.gripper_levels_m);
  return l;
}

json NormalizerJson(const LimitsNormalizer& n) {
  return {{"scale", VectorJson(n.scale())}, {"offset", VectorJson(n.offset())}};
}

}  // namespace

std::string FileSha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  SAIL_THROW_UNLESS(in, "cannot read '" << path << "'");
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  SAIL_THROW_UNLESS(ctx && EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) == 1,
                    "OpenSSL cannot start a SHA-256 digest");
  std::vector<char> buffer(1 << 16);
  while (in.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || in.gcount() > 0)
    SAIL_THROW_UNLESS(
        EVP_DigestUpdate(ctx.get(), buffer.data(), static_cast<size_t>(in.gcount())) == 1,
        "OpenSSL SHA-256 failed on '" << path << "'");
  SAIL_THROW_UNLESS(in.eof(), "reading '" << path << "' failed");
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  SAIL_THROW_UNLESS(EVP_DigestFinal_ex(ctx.get(), digest, &n) == 1,
                    "OpenSSL SHA-256 failed on '" << path << "'");
  static const char* kHex = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

void ReadUntrustedArchiveInChild(const std::string& file, const std::function<void()>& read) {
  // A refusal there is the error: the parser's crashes on such archives vary
  // from one process to the next, so the bytes are not read again here.
  ReadInChildFirst(read, "'" + file + "'", "LibTorch's reader",
                   "the archive is corrupt; restore it or retrain", 120.0);
}

void CheckWeightsDigest(const std::string& dir, const CheckpointMeta& meta) {
  if (meta.weights_sha256.empty()) return;
  const std::string weights = (std::filesystem::path(dir) / "model.pt").string();
  const std::string actual = FileSha256(weights);
  SAIL_THROW_UNLESS(actual == meta.weights_sha256,
                    "checkpoint '" << dir << "': model.pt is not the file its policy.json was "
                                   << "written with (SHA-256 " << actual.substr(0, 16)
                                   << "..., policy.json records "
                                   << meta.weights_sha256.substr(0, 16)
                                   << "...): corrupt, or another checkpoint's weights");
}

void WriteMeta(const std::string& dir, const CheckpointMeta& m) {
  json j = {{"format", kCheckpointFormat},
            {"version", kCheckpointVersion},
            {"config", ConfigJson(m.config)},
            {"layout", LayoutJson(m.layout)},
            {"action_normalizer", NormalizerJson(m.action_normalizer)},
            {"step", m.step},
            {"parameters", m.parameters},
            {"val_loss", m.val_loss},
            {"weights", m.weights}};
  if (m.obs_normalizer.dims() > 0) j["obs_normalizer"] = NormalizerJson(m.obs_normalizer);
  // The weights are always written before their policy.json: the digest is
  // of the model.pt beside it now.
  const std::filesystem::path weights = std::filesystem::path(dir) / "model.pt";
  if (std::filesystem::exists(weights)) j["weights_sha256"] = FileSha256(weights.string());
  const std::filesystem::path final_path = std::filesystem::path(dir) / "policy.json";
  const std::filesystem::path tmp = final_path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    SAIL_THROW_UNLESS(out.good(), "checkpoint: cannot write '" << tmp.string() << "'");
    out << j.dump(2) << "\n";
    SAIL_THROW_UNLESS(out.good(), "checkpoint: writing '" << tmp.string() << "' failed");
  }
  std::filesystem::rename(tmp, final_path);
}

namespace {

// nlohmann converts a floating-point number read into an integer field with a
// plain cast, undefined beyond the integer's range (found by
// fuzz/checkpoint_json_fuzzer: 1e300 as a size). No floating-point quantity of
// a checkpoint comes near 2^31, so any beyond it is refused, with its key.
void CheckFloatMagnitudes(const json& j, const std::string& key, const std::string& file) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    SAIL_THROW_UNLESS(std::abs(v) < 2147483648.0,
                      "checkpoint '" << file << "': '" << key << "' is " << v << ", out of range");
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items()) CheckFloatMagnitudes(v, key + "/" + k, file);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i)
      CheckFloatMagnitudes(j[i], key + "/" + std::to_string(i), file);
  }
}

}  // namespace

CheckpointMeta ReadMeta(const std::string& dir) {
  const std::filesystem::path path = std::filesystem::path(dir) / "policy.json";
  SAIL_THROW_UNLESS(std::filesystem::exists(path),
                    "checkpoint '" << dir << "': no policy.json (not a checkpoint directory?)");
  std::ifstream in(path);
  const json j = json::parse(in, nullptr, false);
  SAIL_THROW_UNLESS(!j.is_discarded() && j.is_object(),
                    "checkpoint '" << path.string() << "' is not valid JSON (corrupt?)");
  CheckFloatMagnitudes(j, "", path.string());
  // "format" and "version" of another JSON kind fail like a wrong value
  // (found by fuzz/checkpoint_json_fuzzer: a string version escaped as
  // nlohmann's type_error).
  const auto format = j.find("format");
  SAIL_THROW_UNLESS(
      format != j.end() && format->is_string() && format->get<std::string>() == kCheckpointFormat,
      "checkpoint '" << path.string() << "' is not a " << kCheckpointFormat << " checkpoint");
  const auto version = j.find("version");
  SAIL_THROW_UNLESS(version != j.end() && version->is_number_integer() &&
                        version->get<long long>() == kCheckpointVersion,
                    "checkpoint '" << path.string() << "' has format version "
                                   << (version == j.end() ? std::string("(none)") : version->dump())
                                   << ", this build reads version " << kCheckpointVersion);
  CheckpointMeta m;
  try {
    m.config = JsonConfig(j.at("config"));
    m.layout = JsonLayout(j.at("layout"));
    m.action_normalizer =
        LimitsNormalizer::FromParams(JsonVector(j.at("action_normalizer").at("scale")),
                                     JsonVector(j.at("action_normalizer").at("offset")));
    if (j.contains("obs_normalizer"))
      m.obs_normalizer =
          LimitsNormalizer::FromParams(JsonVector(j.at("obs_normalizer").at("scale")),
                                       JsonVector(j.at("obs_normalizer").at("offset")));
    m.step = j.at("step").get<int>();
    m.parameters = j.at("parameters").get<long long>();
    m.val_loss = j.value("val_loss", -1.0);
    m.weights = j.value("weights", std::string("float32"));
    m.weights_sha256 = j.value("weights_sha256", std::string());
    SAIL_THROW_UNLESS(m.weights_sha256.empty() || (m.weights_sha256.size() == 64 &&
                                                   m.weights_sha256.find_first_not_of(
                                                       "0123456789abcdef") == std::string::npos),
                      "weights_sha256 must be 64 lower-case hex digits");
    SAIL_THROW_UNLESS(m.weights == "float32" || m.weights == "float16",
                      "weights must be float32 or float16, got '" << m.weights << "'");
  } catch (const json::exception& e) {
    SAIL_THROW("checkpoint '" << path.string() << "': " << e.what());
  } catch (const Error& e) {
    SAIL_THROW("checkpoint '" << path.string() << "': " << e.what());
  }
  try {
    CheckPolicyConfig(m.config);
  } catch (const Error& e) {
    SAIL_THROW("checkpoint '" << path.string() << "': " << e.what());
  }
  // The layout sizes the networks too: bounded before anything allocates.
  SAIL_THROW_UNLESS(m.layout.obs_dim >= 0 && m.layout.obs_dim <= 4096 && m.layout.action_dim >= 1 &&
                        m.layout.action_dim <= 256 && m.layout.image_height_px >= 0 &&
                        m.layout.image_height_px <= 1024 && m.layout.image_width_px >= 0 &&
                        m.layout.image_width_px <= 1024,
                    "checkpoint '" << path.string() << "': layout sizes out of range (obs_dim "
                                   << m.layout.obs_dim << " of at most 4096, action_dim "
                                   << m.layout.action_dim << " of 1..256, images "
                                   << m.layout.image_width_px << "x" << m.layout.image_height_px
                                   << " of at most 1024x1024)");
  SAIL_THROW_UNLESS(
      m.action_normalizer.dims() == m.layout.action_dim &&
          (m.layout.obs_dim == 0 || m.obs_normalizer.dims() == m.layout.obs_dim),
      "checkpoint '" << path.string() << "': normaliser sizes do not match the layout");
  const auto& levels = m.layout.gripper_levels_m;
  SAIL_THROW_UNLESS(
      levels.empty() || static_cast<int>(levels.size()) * kActionDimsPerArm == m.layout.action_dim,
      "checkpoint '" << path.string() << "': gripper_levels_m lists " << levels.size()
                     << " arms for " << m.layout.action_dim << " action dims");
  for (const auto& arm : levels)
    for (double w : arm)
      SAIL_THROW_UNLESS(std::isfinite(w) && w >= 0.0, "checkpoint '" << path.string()
                                                                     << "': gripper level " << w
                                                                     << " m is not a width");
  return m;
}

}  // namespace sail::policy::detail
