# One GoogleTest binary per module (see cmake/ToiHelpers.cmake: toi_test); folders mirror src/.
add_subdirectory(core)
add_subdirectory(data)
add_subdirectory(eval)
add_subdirectory(synth)
add_subdirectory(prep)
add_subdirectory(model)
add_subdirectory(train)
add_subdirectory(infer)
