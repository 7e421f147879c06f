<?xml version="1.0" encoding="UTF-8"?>
<!-- crest QoS per topic class, in the OMG DDS-XML syntax (DDS-XML 1.0, qos_library).
     Read by crest for Cyclone DDS 0.10 (which has no QoS provider of its own) and by the memory
     backend; deploy/qos/fastdds.xml says the same in Fast DDS profile syntax, and the test
     suite checks that both files load to identical policies. Deadlines and leases are durations;
     the realtime samples deadline is reset at run time to deadline_periods / sample_rate_hz.
     A deadline here is the period of crest's own watchdog in each reader (DeadlineWatch): no
     entity gets it as a DDS deadline QoS. -->
<dds xmlns="http://www.omg.org/spec/DDS-XML">
  <qos_library name="crest">
    <!-- samples and commands in lockstep: every sample delivered, in order (bounded KEEP_ALL); no wall-clock deadline in virtual time -->
    <qos_profile name="samples.lockstep">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_ALL_HISTORY_QOS</kind></history>
        <resource_limits><max_samples>10000</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_ALL_HISTORY_QOS</kind></history>
        <resource_limits><max_samples>10000</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datareader_qos>
    </qos_profile>
    <!-- samples and commands in realtime: newest wins; the deadline is a watchdog of 4 periods at 20 kHz, reset from the deploy file's rate at run time -->
    <qos_profile name="samples.realtime">
      <datawriter_qos>
        <reliability><kind>BEST_EFFORT_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>BEST_EFFORT_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datareader_qos>
    </qos_profile>
    <!-- controller_config, excitation_plan, config_status: late joiners get the current value -->
    <qos_profile name="configuration">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datareader_qos>
    </qos_profile>
    <!-- loop_signals blocks, frequency_response: reliable, published off the real-time thread -->
    <qos_profile name="telemetry">
      <datawriter_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>256</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>256</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>DURATION_INFINITE_SEC</sec><nanosec>DURATION_INFINITE_NSEC</nanosec></lease_duration></liveliness>
      </datareader_qos>
    </qos_profile>
    <!-- component_status: best effort at 10 Hz; a missing component shows as a deadline miss and as lost liveliness -->
    <!-- component_status: one keyless instance that every process writes; depth 64 so that
         statuses arriving together are not overwritten before they are read -->
    <qos_profile name="health">
      <datawriter_qos>
        <reliability><kind>BEST_EFFORT_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>64</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>1</sec><nanosec>0</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </datawriter_qos>
      <datareader_qos>
        <reliability><kind>BEST_EFFORT_RELIABILITY_QOS</kind></reliability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>64</depth></history>
        <resource_limits><max_samples>LENGTH_UNLIMITED</max_samples></resource_limits>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <deadline><period><sec>1</sec><nanosec>0</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </datareader_qos>
    </qos_profile>
  </qos_library>
</dds>
