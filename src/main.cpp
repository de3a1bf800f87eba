#include "armd/app.hpp"

int main(int argc, char** argv) { return armd::armdMain(argc, argv); }
