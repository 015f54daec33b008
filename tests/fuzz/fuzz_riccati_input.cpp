// Riccati inputs (riccati_job/riccati_input.hpp, JSON or YAML): refused with an InputError or read; a small
// problem that is read is solved, and the solver returns a status (it never throws), with a finite X
// whenever it says ok.
#include "flexarm/riccati_job/riccati_input.hpp"
#include "flexarm/riccati/riccati.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flexarm;
  fuzz::refused_or_read([&] {
    const RiccatiInput in = load_riccati_input(fuzz::as_file(fuzz::text_of(data, size), "input.json"));
    if (in.problem.A.rows() > 8) return;  // the solver's cost, not the reader's
    const RiccatiResult r = solve_riccati(in.problem);
    if (r.ok() && !(r.X.allFinite() && r.K.allFinite())) fuzz::violated("riccati says ok with a non-finite X or K");
  });
  return 0;
}
