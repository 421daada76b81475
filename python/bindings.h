// Shared by the two translation units of the Python module `lambert._lambert`: the objects
// Python holds (a Scene, a patch mesh with its ray scene) and `interruptible`, which runs library
// work with the GIL released and turns Ctrl-C into KeyboardInterrupt.
//
// The module is a thin layer over the library the CLI uses: every computation is a library call,
// with the options the CLI's flags would give. lambert/__init__.py is the user-facing side
// (keywords, SciPy matrices, warnings); what is here takes plain values and returns NumPy arrays.
#pragma once

#include "core/interrupt.h"
#include "core/ray_scene.h"
#include "meshing/patch_mesh.h"
#include "meshing/scene.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace lambert::python {

namespace py = pybind11;

/// A scene as Python holds it: shared (a patch mesh keeps its scene), never changed after
/// construction except its camera.
struct PyScene {
    std::shared_ptr<Scene> scene;
};

/// A patch mesh, its scene, and the ray scene built on first use (form factors, the solvers and
/// the renderers all trace rays against the same mesh; Embree's BVH is built once).
struct PyPatches {
    std::shared_ptr<const Scene> scene;
    std::shared_ptr<const PatchMesh> mesh;
    const RayScene &rays() const;

  private:
    mutable std::once_flag built_;
    mutable std::vector<std::array<std::uint32_t, 4>> quads_;
    mutable std::unique_ptr<RayScene> rays_;
};

/// Runs `work` on a thread of its own with the GIL released, while this thread polls Python's
/// signal handlers every 50 ms: on Ctrl-C the library's interrupt flag is raised (its loops poll
/// it and throw Interrupted), the work is waited for, and the handler's exception
/// (KeyboardInterrupt) is raised here. `work` must not touch Python objects. The library's
/// exceptions come back as they were thrown (the module's translator maps them). One flag serves
/// the process: a Ctrl-C stops every Lambert call running in it.
template <class Work>
auto interruptible(Work &&work) -> decltype(work()) {
    using Result = decltype(work());
    std::optional<Result> result;
    std::exception_ptr failure;
    std::optional<py::error_already_set> signal_error;
    {
        py::gil_scoped_release released;
        std::mutex mutex;
        std::condition_variable finished;
        bool done = false;
        std::thread worker([&] {
            try {
                result.emplace(work());
            } catch (...) {
                failure = std::current_exception();
            }
            const std::lock_guard lock(mutex);
            done = true;
            finished.notify_one();
        });
        std::unique_lock lock(mutex);
        while (!finished.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) {
            if (signal_error) continue;  // interrupted: waiting for the work to stop
            lock.unlock();
            {
                py::gil_scoped_acquire gil;
                if (PyErr_CheckSignals() != 0) {
                    signal_error.emplace();  // takes the exception the handler set
                    request_interrupt();
                }
            }
            lock.lock();
        }
        lock.unlock();
        worker.join();
    }
    clear_interrupt();
    if (signal_error) throw *signal_error;
    if (failure) std::rethrow_exception(failure);
    return std::move(*result);
}

/// A read-only NumPy view of memory that `owner` keeps alive.
template <class T>
py::array_t<T> view(const T *data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides_bytes, py::handle owner) {
    py::array_t<T> a(shape, strides_bytes, data, owner);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}

/// A new (rows × cols) float64 array filled by f(row, col).
template <class F>
py::array_t<double> matrix(py::ssize_t rows, py::ssize_t cols, F &&f) {
    py::array_t<double> a({rows, cols});
    auto m = a.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < rows; ++i)
        for (py::ssize_t j = 0; j < cols; ++j) m(i, j) = f(i, j);
    return a;
}

void bind_scene(py::module_ &m);
void bind_compute(py::module_ &m);

}  // namespace lambert::python
