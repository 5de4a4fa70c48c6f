<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for the tests and benchmarks: faster discovery only.
     Passed with FASTRTPS_DEFAULT_PROFILES_FILE.  Initial announcements 20 x 100 ms (default
     5 x 100 ms, then every 3 s): discovery across processes well under 0.5 s instead of a
     bimodal 0.25 s / 2.5 s.  Transports are NOT touched: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
     (set by the fixtures) still confines the traffic to this machine. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="liftoff_fast_discovery" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>20</count>
            <period>
              <sec>0</sec>
              <nanosec>100000000</nanosec>
            </period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
