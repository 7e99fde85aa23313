// Prints ExecutableDir() and DataDir() on two lines: install_layout_test copies
// this program into made-up trees to see where a program finds its data.
#include <cstdio>

#include "common/io/install_layout.h"

int main() {
  std::printf("%s\n%s\n", vsgrasp::io::ExecutableDir().c_str(), vsgrasp::io::DataDir().c_str());
  return 0;
}
