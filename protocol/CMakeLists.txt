# The DDS topic contract: IDL, its idlc-generated C types, a typed C++ layer
# over Cyclone's C API, and the shipped Cyclone configurations.
idlc_generate(TARGET sail_msgs_idl FILES idl/sail_msgs.idl WARNINGS no-implicit-extensibility)

sail_add_library(sail_protocol
  SOURCES src/dds.cc src/loopback_sockets.cc src/shared_memory.cc
  PUBLIC_DEPS sail_common
  PRIVATE_DEPS sail_msgs_idl CycloneDDS::ddsc iceoryx_binding_c::iceoryx_binding_c)

# DDS Security's builtin plugins (authentication, access control,
# cryptography): Debian ships them beside libddsc, outside the loader's path,
# so participants name them by their full path.
find_library(SAIL_DDS_SECURITY_AUTH dds_security_auth
  PATH_SUFFIXES libddsc0debian REQUIRED
  DOC "Cyclone DDS's builtin authentication plugin")
get_filename_component(SAIL_DDS_SECURITY_PLUGIN_DIR "${SAIL_DDS_SECURITY_AUTH}" DIRECTORY)
target_compile_definitions(sail_protocol PRIVATE
  SAIL_DDS_SECURITY_PLUGIN_DIR="${SAIL_DDS_SECURITY_PLUGIN_DIR}")
