# Outside agents: programs that speak the message interface without any
# project code (README.md, "The message interface").
add_subdirectory(c-agent)
