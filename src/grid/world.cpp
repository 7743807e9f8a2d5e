#include "explore/grid/world.hpp"

#include <png.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace explore::grid {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& file, const std::string& problem) {
  throw WorldError(file + ": " + problem);
}

/// 8-bit gray image, row 0 at the top; alpha 0 marks "unknown" pixels when present.
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> gray;
  std::vector<uint8_t> alpha;  // empty when the image has no alpha channel
};

GrayImage ReadPng(const std::string& path) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    Fail(path, std::string("cannot decode PNG: ") + image.message);
  }
  const bool has_alpha = (image.format & PNG_FORMAT_FLAG_ALPHA) != 0;
  image.format = PNG_FORMAT_GA;
  std::vector<uint8_t> ga(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, ga.data(), 0, nullptr)) {
    const std::string msg = image.message;
    png_image_free(&image);
    Fail(path, "cannot decode PNG: " + msg);
  }
  GrayImage out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  const size_t n = static_cast<size_t>(out.width) * out.height;
  out.gray.resize(n);
  if (has_alpha) out.alpha.resize(n);
  for (size_t i = 0; i < n; ++i) {
    out.gray[i] = ga[2 * i];
    if (has_alpha) out.alpha[i] = ga[2 * i + 1];
  }
  return out;
}

// Binary (P5) and ASCII (P2) PGM with maxval <= 255, comments allowed.
GrayImage ReadPgm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open image");
  auto token = [&]() {
    std::string t;
    while (in >> t) {
      if (t[0] != '#') return t;
      std::getline(in, t);
    }
    Fail(path, "truncated PGM header");
  };
  const std::string magic = token();
  if (magic != "P5" && magic != "P2") Fail(path, "not a PGM (magic " + magic + ")");
  GrayImage out;
  int maxval = 0;
  try {
    out.width = std::stoi(token());
    out.height = std::stoi(token());
    maxval = std::stoi(token());
  } catch (const std::exception&) {
    Fail(path, "bad PGM header");
  }
  if (out.width <= 0 || out.height <= 0 || maxval <= 0 || maxval > 255) {
    Fail(path, "unsupported PGM size or maxval");
  }
  const size_t n = static_cast<size_t>(out.width) * out.height;
  out.gray.resize(n);
  if (magic == "P5") {
    in.get();  // the single whitespace after maxval
    in.read(reinterpret_cast<char*>(out.gray.data()), static_cast<std::streamsize>(n));
    if (static_cast<size_t>(in.gcount()) != n) Fail(path, "truncated PGM data");
  } else {
    for (size_t i = 0; i < n; ++i) {
      int v;
      if (!(in >> v)) Fail(path, "truncated PGM data");
      out.gray[i] = static_cast<uint8_t>(v);
    }
  }
  if (maxval != 255) {
    for (auto& v : out.gray) v = static_cast<uint8_t>(std::lround(v * 255.0 / maxval));
  }
  return out;
}

GrayImage ReadImage(const std::string& yaml_path, const std::string& image_path) {
  if (!fs::exists(image_path)) Fail(yaml_path, "image '" + image_path + "' does not exist");
  std::string ext = fs::path(image_path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  if (ext == ".png") return ReadPng(image_path);
  if (ext == ".pgm") return ReadPgm(image_path);
  Fail(yaml_path, "image '" + image_path + "' has unsupported format '" + ext +
                      "' (use .png or .pgm)");
}

double GetDouble(const YAML::Node& node, const char* key, const std::string& file) {
  if (!node[key]) Fail(file, std::string("missing key '") + key + "'");
  try {
    return node[key].as<double>();
  } catch (const YAML::Exception&) {
    Fail(file, std::string("key '") + key + "' is not a number");
  }
}

Pose2 ParsePose(const YAML::Node& n, const std::string& file, const std::string& what) {
  if (!n.IsSequence() || (n.size() != 2 && n.size() != 3)) {
    Fail(file, what + " must be [x, y] or [x, y, yaw]");
  }
  try {
    return {n[0].as<double>(), n[1].as<double>(), n.size() == 3 ? n[2].as<double>() : 0.0};
  } catch (const YAML::Exception&) {
    Fail(file, what + " must hold numbers");
  }
}

void Validate(const World& w, const std::string& file) {
  if (w.map.width <= 0 || w.map.height <= 0) Fail(file, "map is empty");
  if (!(w.map.resolution_m > 0.0) || !std::isfinite(w.map.resolution_m)) {
    Fail(file, "resolution must be a positive number of metres per pixel");
  }
  if (w.map.CountFree() == 0) Fail(file, "map has no free space");
  for (size_t i = 0; i < w.start_poses.size(); ++i) {
    const Pose2& p = w.start_poses[i];
    int cx, cy;
    w.map.WorldToCell(p.x, p.y, &cx, &cy);
    std::ostringstream pose;
    pose << "start pose " << i << " (" << p.x << ", " << p.y << ")";
    if (!w.map.InBounds(cx, cy)) Fail(file, pose.str() + " lies outside the map");
    if (w.map.at(cx, cy) != GridMap::kFree) {
      Fail(file, pose.str() + " lies inside a wall or unknown space");
    }
  }
  if (w.start_region) {
    const Box2& b = *w.start_region;
    if (!(b.max_x > b.min_x && b.max_y > b.min_y)) Fail(file, "start_region is empty");
  }
  if (!(w.completion_ratio > 0.0 && w.completion_ratio <= 1.0)) {
    Fail(file, "completion_ratio must lie in (0, 1]");
  }
  if (w.step_limit < 0) Fail(file, "step_limit must be >= 0");
}

}  // namespace

World LoadWorld(const std::string& yaml_path) {
  const std::string file = fs::absolute(yaml_path).lexically_normal().string();
  if (!fs::exists(file)) Fail(file, "world file does not exist");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    Fail(file, std::string("bad YAML: ") + e.what());
  }
  if (!root.IsMap()) Fail(file, "bad YAML: expected a mapping of map_server keys");
  if (!root["image"]) Fail(file, "missing key 'image'");

  World w;
  w.yaml_path = file;
  fs::path image = root["image"].as<std::string>();
  if (image.is_relative()) image = fs::path(file).parent_path() / image;
  w.image_path = image.lexically_normal().string();

  w.map.resolution_m = GetDouble(root, "resolution", file);
  if (!root["origin"] || !root["origin"].IsSequence() || root["origin"].size() != 3) {
    Fail(file, "origin must be [x, y, yaw]");
  }
  const Pose2 origin = ParsePose(root["origin"], file, "origin");
  if (std::abs(origin.yaw) > 1e-9) Fail(file, "rotated map origins (yaw != 0) are not supported");
  w.map.origin_x_m = origin.x;
  w.map.origin_y_m = origin.y;
  const bool negate = root["negate"] ? root["negate"].as<int>() != 0 : false;
  const double occupied_thresh = root["occupied_thresh"] ? GetDouble(root, "occupied_thresh", file)
                                                         : 0.65;
  const double free_thresh = root["free_thresh"] ? GetDouble(root, "free_thresh", file) : 0.196;
  if (!(free_thresh < occupied_thresh)) Fail(file, "free_thresh must be below occupied_thresh");

  const GrayImage img = ReadImage(file, w.image_path);
  w.map.width = img.width;
  w.map.height = img.height;
  w.map.cells.resize(static_cast<size_t>(img.width) * img.height);
  for (int r = 0; r < img.height; ++r) {
    for (int c = 0; c < img.width; ++c) {
      const size_t i = static_cast<size_t>(r) * img.width + c;
      // map_server trinary mode: p = (255 - v) / 255, image row 0 is the top (max y).
      const double v = img.gray[i];
      const double p = negate ? v / 255.0 : (255.0 - v) / 255.0;
      int8_t cell = GridMap::kUnknown;
      if (!img.alpha.empty() && img.alpha[i] < 128) {
        cell = GridMap::kUnknown;
      } else if (p > occupied_thresh) {
        cell = GridMap::kOccupied;
      } else if (p < free_thresh) {
        cell = GridMap::kFree;
      }
      w.map.cells[static_cast<size_t>(img.height - 1 - r) * img.width + c] = cell;
    }
  }

  if (const YAML::Node ex = root["explore"]) {
    if (!ex.IsMap()) Fail(file, "'explore' must be a mapping");
    if (const YAML::Node sp = ex["start_poses"]) {
      if (!sp.IsSequence()) Fail(file, "explore.start_poses must be a list of [x, y, yaw]");
      for (size_t i = 0; i < sp.size(); ++i) {
        w.start_poses.push_back(ParsePose(sp[i], file, "explore.start_poses[" +
                                                           std::to_string(i) + "]"));
      }
    }
    if (const YAML::Node sr = ex["start_region"]) {
      if (!sr["min"] || !sr["max"]) Fail(file, "explore.start_region needs min and max");
      const Pose2 lo = ParsePose(sr["min"], file, "explore.start_region.min");
      const Pose2 hi = ParsePose(sr["max"], file, "explore.start_region.max");
      w.start_region = Box2{lo.x, lo.y, hi.x, hi.y};
    }
    if (ex["completion_ratio"]) w.completion_ratio = GetDouble(ex, "completion_ratio", file);
    if (ex["step_limit"]) w.step_limit = static_cast<int>(GetDouble(ex, "step_limit", file));
  }
  Validate(w, file);
  return w;
}

World MakeWorld(GridMap map, std::vector<Pose2> start_poses, const std::string& name) {
  World w;
  w.yaml_path = name;
  w.map = std::move(map);
  if (w.map.cells.size() != static_cast<size_t>(w.map.width) * w.map.height) {
    Fail(name, "cells size does not match width * height");
  }
  w.start_poses = std::move(start_poses);
  Validate(w, name);
  return w;
}

}  // namespace explore::grid
