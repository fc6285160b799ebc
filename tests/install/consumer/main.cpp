// A user's program: includes everything, uses a little of it.
#include <tec/tec.hpp>

#if defined(TEC_COMPILED)
#error "the header-only consumer links tec::tec alone: nothing may define TEC_COMPILED"
#endif

#include <iostream>

int main() {
  tec::PointCloudd cloud;
  cloud.positions.resize(3, 2);
  cloud.positions << 0, 1, 0, 0, 0, 0;
  if (cloud.size() != 2) return 1;
  std::cout << "consumer sees tec " << tec::version_string << " with " << cloud.size()
            << " points\n";
  return 0;
}
