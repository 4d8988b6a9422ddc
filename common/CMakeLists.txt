# The libraries of common/, each depending only on the ones before it:
# util -> geometry -> map -> photometric -> {stages, partition}.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(map)
add_subdirectory(photometric)
add_subdirectory(stages)
add_subdirectory(partition)
# Synthetic scenes and the seeded drift, for tests, benchmarks and
# dpba_synth.
add_subdirectory(synth)
