<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile a worker uses unless FASTRTPS_DEFAULT_PROFILES_FILE is set: a short
     participant lease, so that a killed worker (SIGKILL, container killed, host gone) leaves the
     master's graph within ~3 s instead of Fast DDS's default 20 s, and its requests are re-sent. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="sa_qd_short_lease" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><nanosec>750000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
