# Finds every dependency of vsgrasp. Each failure names the Debian package that
# provides it, so a user on a fresh machine knows what to install (or simply runs
# scripts/install-deps, which installs all of them).

include(FindPackageHandleStandardArgs)
find_package(PkgConfig QUIET)

# vsgrasp_require(<found-var> <debian-package> <what>)
function(vsgrasp_require found deb what)
  if(NOT ${found})
    message(FATAL_ERROR
      "vsgrasp: ${what} not found. Install the Debian package '${deb}' "
      "(or run scripts/install-deps as root, which installs every dependency).")
  endif()
endfunction()

if(NOT PkgConfig_FOUND)
  message(FATAL_ERROR "vsgrasp: pkg-config not found. Install the Debian package "
    "'pkg-config' (or run scripts/install-deps as root).")
endif()

find_package(Eigen3 3.4 QUIET NO_MODULE)
vsgrasp_require(Eigen3_FOUND libeigen3-dev "Eigen 3.4")

find_package(OpenCV 4.6 QUIET COMPONENTS
  core imgproc imgcodecs videoio calib3d objdetect aruco wechat_qrcode)
vsgrasp_require(OpenCV_FOUND libopencv-dev "OpenCV 4.6 (with contrib aruco, wechat_qrcode)")

find_package(nlohmann_json 3 QUIET)
vsgrasp_require(nlohmann_json_FOUND nlohmann-json3-dev "nlohmann JSON")

# Settings files in YAML (common/io/settings.h); target yaml-cpp.
find_package(yaml-cpp 0.7 QUIET)
vsgrasp_require(yaml-cpp_FOUND libyaml-cpp-dev "yaml-cpp")

# LCM ships no CMake config, only pkg-config; lcm-gen and the Java jar come
# from separate packages.
pkg_check_modules(LCM QUIET IMPORTED_TARGET lcm)
vsgrasp_require(LCM_FOUND liblcm-dev "LCM library")
find_program(LCM_GEN_EXECUTABLE lcm-gen)
vsgrasp_require(LCM_GEN_EXECUTABLE liblcm-bin "lcm-gen")
find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java NO_DEFAULT_PATH)
vsgrasp_require(LCM_JAR liblcm-java "lcm.jar (for lcm-spy)")
find_package(Java 11 QUIET COMPONENTS Development)
vsgrasp_require(Java_FOUND default-jdk-headless "Java compiler (for the lcm-spy type jar)")
include(UseJava)
# Analysis scripts use Debian's python3 packages (numpy, matplotlib), so prefer
# Debian's interpreter over any other python3 earlier on PATH.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.9 QUIET COMPONENTS Interpreter)
vsgrasp_require(Python3_FOUND python3 "Python 3")

pkg_check_modules(ZBAR QUIET IMPORTED_TARGET zbar)
vsgrasp_require(ZBAR_FOUND libzbar-dev "zbar")

find_package(apriltag QUIET)
vsgrasp_require(apriltag_FOUND libapriltag-dev "AprilTag 3")

find_package(mujoco 2.2 QUIET)
vsgrasp_require(mujoco_FOUND "libmujoco-dev libqhull-dev" "MuJoCo 2.2")

find_package(OpenGL QUIET COMPONENTS EGL)
vsgrasp_require(OpenGL_EGL_FOUND "libegl-dev libegl1-mesa-dev" "EGL (headless rendering)")

find_package(Threads REQUIRED)

find_package(GTest QUIET)
vsgrasp_require(GTest_FOUND libgtest-dev "GoogleTest")
find_package(benchmark QUIET)
vsgrasp_require(benchmark_FOUND libbenchmark-dev "Google Benchmark")
