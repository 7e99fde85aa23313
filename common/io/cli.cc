#include "common/io/cli.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace vsgrasp::cli {

double ParseFiniteDouble(const std::string& text, const std::string& what) {
  if (text.empty()) throw CliError(what + ": empty, expected a number");
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(begin, &end);
  if (end == begin || *end != '\0') {
    throw CliError(what + ": '" + text + "' is not a number");
  }
  if (errno == ERANGE || !std::isfinite(value)) {
    throw CliError(what + ": '" + text + "' is not a finite number");
  }
  return value;
}

int ParseRtPriority(const std::string& text) {
  const double p = ParseFiniteDouble(text, "--rt-priority");
  if (p < 0 || p > 99 || p != std::floor(p))
    throw CliError("--rt-priority must be a whole number in [0, 99]");
  return static_cast<int>(p);
}

double FiniteNumberFromJson(const nlohmann::json& value, const std::string& what) {
  if (!value.is_number()) {
    throw CliError(what + ": expected a number, got " + value.dump());
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw CliError(what + ": not a finite number");
  return x;
}

nlohmann::json TransformToJson(const Transform& T) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 4; ++j) row.push_back(T.matrix()(i, j));
    rows.push_back(row);
  }
  const Eigen::Vector3d rpy = RpyFromRotation(T.linear());
  const Eigen::Vector3d p = T.translation();
  return {{"T", rows}, {"rpy", {rpy.x(), rpy.y(), rpy.z()}}, {"p", {p.x(), p.y(), p.z()}}};
}

namespace {

Eigen::Vector3d Vector3FromJson(const nlohmann::json& value, const std::string& what) {
  if (!value.is_array() || value.size() != 3) {
    throw CliError(what + ": expected an array of 3 numbers");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    v[i] = FiniteNumberFromJson(value[i], what + "[" + std::to_string(i) + "]");
  }
  return v;
}

}  // namespace

Transform TransformFromJson(const nlohmann::json& value, const std::string& what) {
  if (!value.is_object()) throw CliError(what + ": expected an object");
  if (value.contains("T")) {
    const nlohmann::json& rows = value["T"];
    if (!rows.is_array() || rows.size() != 4) {
      throw CliError(what + ".T: expected 4 rows of 4 numbers");
    }
    Eigen::Matrix4d M;
    for (int i = 0; i < 4; ++i) {
      if (!rows[i].is_array() || rows[i].size() != 4) {
        throw CliError(what + ".T: expected 4 rows of 4 numbers");
      }
      for (int j = 0; j < 4; ++j) {
        M(i, j) = FiniteNumberFromJson(
            rows[i][j], what + ".T[" + std::to_string(i) + "][" + std::to_string(j) + "]");
      }
    }
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0) {
      throw CliError(what + ".T: the rotation block is not a rotation matrix");
    }
    if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
      throw CliError(what + ".T: the last row must be [0, 0, 0, 1]");
    }
    Transform T = Transform::Identity();
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
  }
  if (value.contains("rpy") && value.contains("p")) {
    return TransformFromRpyP(Vector3FromJson(value["rpy"], what + ".rpy"),
                             Vector3FromJson(value["p"], what + ".p"));
  }
  throw CliError(what + ": expected {\"rpy\": [r, p, y], \"p\": [x, y, z]} or {\"T\": [[...]]}");
}

int RunCli(const char* tool, int (*body)(int, char**), int argc, char** argv) {
  try {
    return body(argc, argv);
  } catch (const CliError& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool, e.what());
    return 2;
  } catch (const nlohmann::json::exception& e) {
    std::fprintf(stderr, "%s: error: bad JSON: %s\n", tool, e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", tool, e.what());
    return 3;
  }
}

}  // namespace vsgrasp::cli
