// An outside project using the installed hypotrack: labels and regions of a two-part body.
#include <hypotrack/model/body_model.hpp>
#include <iostream>

int main() {
  hypotrack::BodyModel body;
  body.parts.resize(2);
  body.parts[1].primitive.kind = hypotrack::PrimitiveKind::Ellipsoid;
  std::cout << "parts " << body.parts.size() << " regions " << body.atomic_region_count() << '\n';
  return hypotrack::label_part(hypotrack::make_label(1, 3)) == 1 ? 0 : 1;
}
