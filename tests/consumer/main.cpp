// Reads a cloud through the installed vpod package and prints its point count.
#include <vpod/io/cloud_io.hpp>
#include <vpod/io/error.hpp>

#include <iostream>

int main(int argc, char** argv) {
    if (argc != 2) return 1;
    try {
        std::cout << vpod::read_cloud(argv[1]).size() << "\n";
    } catch (const vpod::IoError& error) {
        std::cerr << error.what() << "\n";
        return 2;
    }
    return 0;
}
