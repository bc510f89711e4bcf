#include <CLI/CLI.hpp>
int main(int argc, char** argv) {
  CLI::App app{"mecanum"};
  CLI11_PARSE(app, argc, argv);
  return 0;
}
