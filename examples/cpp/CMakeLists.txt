# A program outside toi's tree that uses the installed library:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build-example
#   build-example/toi_stream RUN [FRAMES]
cmake_minimum_required(VERSION 3.18)
project(toi_stream_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(toi CONFIG REQUIRED)
add_executable(toi_stream stream.cpp)
target_link_libraries(toi_stream PRIVATE toi::infer)
