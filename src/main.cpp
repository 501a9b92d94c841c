// comicpass: entry point.
#include "cli.h"

int main(int argc, char** argv) { return comicpass::run_cli(argc, argv); }
