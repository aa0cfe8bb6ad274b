// The lists of a dataset or a result (frames, lines, line sets, ...) and the members that hold
// objects, bound so that no Python object outlives what it points into.
//
// An element taken from a list (`f = dataset.frames[0]`) is a wrapper that points into the C++
// vector, so that `dataset.frames[0].id = "a"` changes the dataset. Whenever a list changes
// (append, extend, insert, pop, del, clear, assignment of an element, a slice or a whole list),
// the wrappers held of its elements follow them, as Python's own lists behave:
// - an element that stays in the list (moved by a reallocation or a shift) keeps its wrapper,
//   which is pointed at the element's new place: `f` is still `dataset.frames[k]`;
// - an element that leaves the list is moved, with its own lists' storage, into a new object that
//   its wrapper owns (`f = d.frames.pop(0)` is the popped frame; after `clear` a held frame keeps
//   its values and its lines).
// The same holds for the objects a member holds (`t = frame.truth`; `frame.truth = None`: `t` keeps
// the old pose). The wrappers are found in pybind11's registry of instances by address, and moved
// there (pybind11 2.10's detail API: registered_instances, value_and_holder).
#pragma once

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <utility>
#include <vector>

#include "bindings.h"

// The registry's layout (internals::registered_instances, value_and_holder) is pybind11 2's, as
// Debian 12 ships it (2.10); a free-threaded build shards it.
#if PYBIND11_VERSION_MAJOR != 2 || defined(Py_GIL_DISABLED)
#error "python/src/lists.h reads pybind11 2's registry of instances: check it against this pybind11"
#endif

namespace groundcal::python {

// A Python wrapper whose value lies inside an object that is about to move or go away.
struct Held {
  py::detail::instance* instance;
  const py::detail::type_info* type;
  const char* value;  // the wrapper's value pointer
};

// The wrappers whose values lie in [begin, begin + bytes), whole.
std::vector<Held> HeldIn(const void* begin, std::size_t bytes);
// Points held[i] at to[i] (and the registry with it).
void Repoint(const std::vector<Held>& held, const std::vector<char*>& to);

// Moves `slot`'s value into a new object, together with the wrappers held of it or of its members
// (at the same offsets), so that `slot` can be overwritten or destroyed. The wrapper of the value
// itself (when there is one) owns the new object, otherwise a new wrapper does, which those of its
// members keep alive. Returns the owning wrapper; None when nothing was held, unless `always`.
template <typename T>
py::object Detach(T& slot, bool always = false) {
  const char* base = reinterpret_cast<const char*>(&slot);
  const std::vector<Held> held = HeldIn(base, sizeof(T));
  if (held.empty() && !always) return py::none();
  auto value = std::make_unique<T>(std::move(slot));
  char* to_base = reinterpret_cast<char*>(value.get());
  const Held* owner = nullptr;
  std::vector<char*> to;
  for (const Held& h : held) {
    if (h.value == base && *h.type->cpptype == typeid(T)) owner = &h;
    to.push_back(to_base + (h.value - base));
  }
  Repoint(held, to);
  if (owner) {
    auto v_h = owner->instance->get_value_and_holder(owner->type);
    if (v_h.holder_constructed())
      throw std::logic_error("groundcal: a list element owned its value");
    using Holder = typename py::class_<T>::holder_type;
    new (std::addressof(v_h.holder<Holder>())) Holder(value.release());
    v_h.set_holder_constructed();
    owner->instance->owned = true;
    return py::reinterpret_borrow<py::object>(reinterpret_cast<PyObject*>(owner->instance));
  }
  py::object object = py::cast(value.release(), py::return_value_policy::take_ownership);
  for (const Held& h : held) {
    py::detail::keep_alive_impl(py::handle(reinterpret_cast<PyObject*>(h.instance)), object);
  }
  return object;
}

// Runs `change` on `v`, the wrappers held of its elements following them: new_index(k) is where
// the element at k before the change is after it, or -1 when the change removes it (detached
// first).
template <typename T, typename NewIndex, typename Change>
void ChangeList(std::vector<T>& v, const NewIndex& new_index, const Change& change) {
  const char* base = reinterpret_cast<const char*>(v.data());
  std::vector<Held> moved;
  std::vector<std::pair<std::ptrdiff_t, std::size_t>> where;  // new index, offset in the element
  if (!v.empty()) {
    std::vector<bool> detached(v.size(), false);
    for (const Held& h : HeldIn(base, v.size() * sizeof(T))) {
      const auto k = static_cast<std::size_t>(h.value - base) / sizeof(T);
      const std::ptrdiff_t to = new_index(k);
      if (to < 0) {
        if (!detached[k]) Detach(v[k]);
        detached[k] = true;
      } else {
        moved.push_back(h);
        where.emplace_back(to, static_cast<std::size_t>(h.value - base) % sizeof(T));
      }
    }
  }
  change();
  if (moved.empty()) return;
  char* new_base = reinterpret_cast<char*>(v.data());
  std::vector<char*> to;
  for (const auto& [index, offset] : where) {
    to.push_back(new_base + static_cast<std::size_t>(index) * sizeof(T) + offset);
  }
  Repoint(moved, to);
}

// Assigning a member that holds objects: the wrappers held of the old value keep it (detached).
template <typename M>
void AssignMember(M& member, const M& value) {
  M copy(value);  // `value` may be (in) the member itself
  Detach(member);
  member = std::move(copy);
}
template <typename M>
void AssignMember(std::optional<M>& member, const std::optional<M>& value) {
  std::optional<M> copy(value);
  if (member) Detach(*member);
  member = std::move(copy);
}
template <typename T>
void AssignMember(std::vector<T>& member, const std::vector<T>& value) {
  std::vector<T> copy(value);
  ChangeList(
      member, [](std::size_t) { return std::ptrdiff_t{-1}; }, [&] { member = std::move(copy); });
}

// A member that holds objects (a list, a pose, a camera, an optional one) as a property: reading
// gives the member itself (changing it changes the object), assigning goes through AssignMember.
template <typename C, typename M, typename... Extra>
void Member(py::class_<C>& cls, const char* name, M C::*member, const Extra&... extra) {
  cls.def_property(
      name, [member](C& c) -> M& { return c.*member; },
      [member](C& c, const M& value) { AssignMember(c.*member, value); }, extra...);
}

// A point member (Eigen::Vector2d) as a property: reading gives a read-only (2,) copy (a view
// would outlive the element when its list moves it).
template <typename C, typename... Extra>
void PointMember(py::class_<C>& cls, const char* name, Eigen::Vector2d C::*member,
                 const Extra&... extra) {
  cls.def_property(
      name,
      [member](const C& c) {
        py::array_t<double> point(2);
        point.mutable_at(0) = (c.*member).x();
        point.mutable_at(1) = (c.*member).y();
        point.attr("setflags")(py::arg("write") = false);
        return point;
      },
      [member](C& c, const Eigen::Vector2d& point) { c.*member = point; }, extra...);
}

// An index of a list of n elements as Python's: from the end when negative; IndexError outside.
std::size_t ListIndex(std::ptrdiff_t i, std::size_t n);

// Copies of the items of a Python iterable of T; TypeError naming the list and the item's type.
template <typename T>
std::vector<T> ListItems(const py::iterable& items, const char* list) {
  std::vector<T> out;
  for (const py::handle item : items) {
    try {
      out.push_back(item.cast<const T&>());
    } catch (const py::cast_error&) {
      const std::string want = py::str(py::type::of<T>().attr("__name__"));
      const std::string got = py::str(py::type::handle_of(item).attr("__name__"));
      throw py::type_error(std::string(list) + " holds " + want + " objects, got " + got);
    }
  }
  return out;
}

// The list class of std::vector<T> (opaque: the C++ object's own), with Python's list methods
// append, extend, insert, pop, clear, len, indexing, slicing, del and iteration (by index, as
// Python's lists: it sees what the loop appends); assignable from any Python iterable of T. A
// slice reads as a new list of copies.
template <typename T>
void BindList(py::module_& m, const char* name) {
  using V = std::vector<T>;
  using Index = std::ptrdiff_t;
  const auto same = [](std::size_t k) { return static_cast<Index>(k); };
  py::class_<V> cls(m, name,
                    "A list of the object's own elements (python/README.md, 'Lists'): an element "
                    "taken from it stays that element while the list changes.");
  cls.def(py::init<>())
      .def(py::init([name](const py::iterable& items) { return ListItems<T>(items, name); }),
           py::arg("items"))
      .def("__len__", [](const V& v) { return v.size(); })
      .def("__bool__", [](const V& v) { return !v.empty(); })
      .def("__iter__",
           [](const py::object& self) {
             PyObject* it = PySeqIter_New(self.ptr());
             if (!it) throw py::error_already_set();
             return py::reinterpret_steal<py::iterator>(it);
           })
      .def(
          "__getitem__", [](V& v, Index i) -> T& { return v[ListIndex(i, v.size())]; },
          py::return_value_policy::reference_internal, py::arg("i"))
      .def(
          "__getitem__",
          [](const V& v, const py::slice& slice) {
            py::ssize_t start = 0, stop = 0, step = 0, length = 0;
            if (!slice.compute(static_cast<py::ssize_t>(v.size()), &start, &stop, &step, &length)) {
              throw py::error_already_set();
            }
            V out;
            for (py::ssize_t i = 0; i < length; ++i) out.push_back(v[start + i * step]);
            return out;
          },
          py::arg("slice"))
      .def(
          "__setitem__",
          [](V& v, Index i, const T& item) {
            const std::size_t k = ListIndex(i, v.size());
            T copy(item);
            ChangeList(
                v, [k](std::size_t j) { return j == k ? Index{-1} : static_cast<Index>(j); },
                [&] { v[k] = std::move(copy); });
          },
          py::arg("i"), py::arg("item"))
      .def(
          "__setitem__",
          [name](V& v, const py::slice& slice, const py::iterable& values) {
            auto items = ListItems<T>(values, name);
            py::ssize_t start = 0, stop = 0, step = 0, length = 0;
            if (!slice.compute(static_cast<py::ssize_t>(v.size()), &start, &stop, &step, &length)) {
              throw py::error_already_set();
            }
            const auto first = static_cast<std::size_t>(start);
            const auto count = static_cast<std::size_t>(length);
            if (step == 1) {
              ChangeList(
                  v,
                  [&](std::size_t k) {
                    if (k < first) return static_cast<Index>(k);
                    if (k < first + count) return Index{-1};
                    return static_cast<Index>(k - count + items.size());
                  },
                  [&] {
                    const auto at = v.begin() + start;
                    v.insert(v.erase(at, at + length), std::make_move_iterator(items.begin()),
                             std::make_move_iterator(items.end()));
                  });
              return;
            }
            if (items.size() != count) {
              throw py::value_error("attempt to assign sequence of size " +
                                    std::to_string(items.size()) + " to extended slice of size " +
                                    std::to_string(count));
            }
            std::vector<bool> replaced(v.size(), false);
            for (py::ssize_t i = 0; i < length; ++i) replaced[start + i * step] = true;
            ChangeList(
                v, [&](std::size_t k) { return replaced[k] ? Index{-1} : static_cast<Index>(k); },
                [&] {
                  for (py::ssize_t i = 0; i < length; ++i) {
                    v[start + i * step] = std::move(items[i]);
                  }
                });
          },
          py::arg("slice"), py::arg("items"))
      .def(
          "__delitem__",
          [](V& v, Index i) {
            const std::size_t k = ListIndex(i, v.size());
            ChangeList(
                v,
                [k](std::size_t j) {
                  return j == k ? Index{-1} : static_cast<Index>(j < k ? j : j - 1);
                },
                [&] { v.erase(v.begin() + static_cast<Index>(k)); });
          },
          py::arg("i"))
      .def(
          "__delitem__",
          [](V& v, const py::slice& slice) {
            py::ssize_t start = 0, stop = 0, step = 0, length = 0;
            if (!slice.compute(static_cast<py::ssize_t>(v.size()), &start, &stop, &step, &length)) {
              throw py::error_already_set();
            }
            std::vector<bool> removed(v.size(), false);
            for (py::ssize_t i = 0; i < length; ++i) removed[start + i * step] = true;
            std::vector<Index> to(v.size(), -1);
            Index kept = 0;
            for (std::size_t k = 0; k < v.size(); ++k) {
              if (!removed[k]) to[k] = kept++;
            }
            ChangeList(
                v, [&](std::size_t k) { return to[k]; },
                [&] {
                  V rest;
                  rest.reserve(static_cast<std::size_t>(kept));
                  for (std::size_t k = 0; k < v.size(); ++k) {
                    if (!removed[k]) rest.push_back(std::move(v[k]));
                  }
                  v = std::move(rest);
                });
          },
          py::arg("slice"))
      .def(
          "append",
          [same](V& v, const T& item) {
            T copy(item);  // `item` may be an element of v
            if (v.size() < v.capacity()) {
              v.push_back(std::move(copy));
            } else {
              ChangeList(v, same, [&] { v.push_back(std::move(copy)); });
            }
          },
          py::arg("item"))
      .def(
          "extend",
          [name, same](V& v, const py::iterable& values) {
            auto items = ListItems<T>(values, name);  // first: `values` may be v
            const auto grow = [&] {
              v.insert(v.end(), std::make_move_iterator(items.begin()),
                       std::make_move_iterator(items.end()));
            };
            if (v.size() + items.size() <= v.capacity()) {
              grow();
            } else {
              ChangeList(v, same, grow);
            }
          },
          py::arg("items"))
      .def(
          "insert",
          [](V& v, Index i, const T& item) {
            const auto n = static_cast<Index>(v.size());
            if (i < 0) i += n;
            const Index at = std::clamp<Index>(i, 0, n);
            T copy(item);
            ChangeList(
                v,
                [at](std::size_t j) {
                  return static_cast<Index>(j) < at ? static_cast<Index>(j)
                                                    : static_cast<Index>(j) + 1;
                },
                [&] { v.insert(v.begin() + at, std::move(copy)); });
          },
          py::arg("i"), py::arg("item"))
      .def(
          "pop",
          [](V& v, Index i) {
            if (v.empty()) throw py::index_error("pop from empty list");
            const auto n = static_cast<Index>(v.size());
            if (i < 0) i += n;
            if (i < 0 || i >= n) throw py::index_error("pop index out of range");
            const auto k = static_cast<std::size_t>(i);
            py::object popped = Detach(v[k], /*always=*/true);
            ChangeList(
                v,
                [k](std::size_t j) {
                  return j == k ? Index{-1} : static_cast<Index>(j < k ? j : j - 1);
                },
                [&] { v.erase(v.begin() + i); });
            return popped;
          },
          py::arg("i") = -1)
      .def("clear", [](V& v) {
        ChangeList(
            v, [](std::size_t) { return Index{-1}; }, [&] { v.clear(); });
      });
  py::implicitly_convertible<py::iterable, V>();
}

}  // namespace groundcal::python
