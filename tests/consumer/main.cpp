#include <mcpc/mcpc.hpp>
int main() { return 0; }
