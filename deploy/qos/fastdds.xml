<?xml version="1.0" encoding="UTF-8"?>
<!-- crest QoS per topic class for Fast DDS 2.9 (profile syntax). The same semantics as
     deploy/qos/cyclonedds.xml; the test suite checks that both load to identical policies.
     Data sharing is set in code: on for realtime samples between unsecured participants with
     shared memory, off for every other endpoint (Fast 2.9 would turn it on for plain types and,
     over UDP only, double the datagrams). The liveliness announcement period must be shorter
     than the lease, or Fast DDS rejects the profile. A deadline here is the period of crest's
     own watchdog in each reader (DeadlineWatch): no entity gets it as a DDS deadline QoS, since
     Fast DDS 2.9 wakes its event thread at every write and every arrival to re-arm one. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- samples and commands in lockstep: every sample delivered, in order (bounded KEEP_ALL); no wall-clock deadline in virtual time -->
    <!-- max_samples_per_instance: Fast's default (400) would cap KEEP_ALL at 400 unacknowledged
         samples. heartbeatPeriod: a Cyclone reader acknowledges only when a heartbeat asks, and
         Fast's default period (3 s) lets the writer fill up and refuse samples mid-run. -->
    <data_writer profile_name="samples.lockstep">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos><resourceLimitsQos><max_samples>10000</max_samples><max_instances>1</max_instances><max_samples_per_instance>10000</max_samples_per_instance><allocated_samples>100</allocated_samples></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="samples.lockstep">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos><resourceLimitsQos><max_samples>10000</max_samples><max_instances>1</max_instances><max_samples_per_instance>10000</max_samples_per_instance><allocated_samples>100</allocated_samples></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- samples and commands in realtime: newest wins; the deadline is a watchdog of 4 periods at 20 kHz, reset from the deploy file's rate at run time -->
    <data_writer profile_name="samples.realtime">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000</nanosec></period></deadline>
      </qos>
    </data_writer>
    <data_reader profile_name="samples.realtime">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000</nanosec></period></deadline>
      </qos>
    </data_reader>
    <!-- controller_config, excitation_plan, config_status: late joiners get the current value -->
    <data_writer profile_name="configuration">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="configuration">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- loop_signals blocks, frequency_response: reliable, published off the real-time thread -->
    <data_writer profile_name="telemetry">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="telemetry">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- component_status: best effort at 10 Hz; a missing component shows as a deadline miss and as lost liveliness -->
    <!-- health: every process writes component_status to one (keyless) instance, so the reader
         keeps 64 samples: with depth 1, statuses of processes publishing in the same 10 ms went
         missing until their timers drifted apart (seconds of start-up). -->
    <data_writer profile_name="health">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>1</sec><nanosec>0</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period></liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="health">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>1</sec><nanosec>0</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration><announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period></liveliness>
      </qos>
    </data_reader>
  </profiles>
</dds>
