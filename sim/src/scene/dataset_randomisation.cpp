// Validation of DatasetRandomisation built in code; scene files are checked by the
// `dataset:` section parser (scene/parse_dataset.cpp) with the same table.
#include "lfsim/sim/dataset_randomisation.hpp"

namespace lfsim::sim {

void validate(const DatasetRandomisation& c) { core::check_section(dataset_tables::config(), c, "dataset"); }

}  // namespace lfsim::sim
