#include "catalog/catalog.hpp"

#include "actuator_output/actuator_output_ports.hpp"
#include "encoder_acquisition/encoder_acquisition_ports.hpp"
#include "frequency_identifier/frequency_identifier_ports.hpp"
#include "plant_emulator/plant_emulator_ports.hpp"
#include "reset_controller/reset_controller_ports.hpp"

namespace crest::components {

const runtime::Catalog& CrestCatalog() {
  static const runtime::Catalog catalog({&PlantEmulatorPorts(), &EncoderAcquisitionPorts(),
                                         &ResetControllerPorts(), &ActuatorOutputPorts(),
                                         &FrequencyIdentifierPorts()});
  return catalog;
}

}  // namespace crest::components
