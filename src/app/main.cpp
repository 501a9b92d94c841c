// comicpass: entry point.
#include "app/cli.h"

int main(int argc, char** argv) { return comicpass::run_cli(argc, argv); }
