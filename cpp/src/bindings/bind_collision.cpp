// Bindings for hapticsim/collision/contact_query.hpp.
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/collision/contact_query.hpp"

namespace hapticsim::bindings {

void BindCollision(py::module_& m) {
  py::class_<ContactRequest>(m, "ContactRequest", "Options of a contact query.")
      .def(py::init<>())
      .def(py::init([](int max_contacts, bool check_pad, double broad_phase_margin_m) {
             ContactRequest r;
             r.max_contacts = max_contacts;
             r.check_pad = check_pad;
             r.broad_phase_margin_m = broad_phase_margin_m;
             r.Validate();
             return r;
           }),
           py::kw_only(), py::arg("max_contacts") = ContactRequest().max_contacts,
           py::arg("check_pad") = ContactRequest().check_pad,
           py::arg("broad_phase_margin_m") = ContactRequest().broad_phase_margin_m)
      .def_readwrite("max_contacts", &ContactRequest::max_contacts)
      .def_readwrite("check_pad", &ContactRequest::check_pad)
      .def_readwrite("broad_phase_margin_m", &ContactRequest::broad_phase_margin_m)
      .def("validate", &ContactRequest::Validate);

  py::class_<ContactPoint>(m, "ContactPoint",
                           "One plank-pair contact: position (world, m), unit normal out of the outer pipe "
                           "towards the inner pipe, penetration depth (m).")
      .def_property_readonly("position_world_m", [](const ContactPoint& c) { return FromVector3(c.position_world_m); })
      .def_property_readonly("normal_world", [](const ContactPoint& c) { return FromVector3(c.normal_world); })
      .def_readonly("depth_m", &ContactPoint::depth_m)
      .def_readonly("outer_plank", &ContactPoint::outer_plank)
      .def_readonly("inner_plank", &ContactPoint::inner_plank)
      .def("__repr__", [](const ContactPoint& c) {
        return "ContactPoint(depth_m=" + std::to_string(c.depth_m) + ", outer_plank=" + std::to_string(c.outer_plank) +
               ", inner_plank=" + std::to_string(c.inner_plank) + ")";
      });

  py::class_<ContactResult>(m, "ContactResult", "delta_coll, the contact set PT (deepest first) and the pad flag.")
      .def(py::init<>())
      .def_readonly("in_collision", &ContactResult::in_collision)
      .def_readonly("contacts", &ContactResult::contacts)
      .def_readonly("max_depth_m", &ContactResult::max_depth_m)
      .def_property_readonly("closest_point_world_m",
                             [](const ContactResult& r) { return FromVector3(r.closest_point_world_m); })
      .def_property_readonly("closest_normal_world",
                             [](const ContactResult& r) { return FromVector3(r.closest_normal_world); })
      .def_readonly("pad_contact", &ContactResult::pad_contact)
      .def_readonly("narrow_phase_pairs", &ContactResult::narrow_phase_pairs);

  py::class_<ContactQuery>(m, "ContactQuery",
                           "Broad phase + FCL box-box narrow phase between the inner and the outer pipe.")
      .def(py::init<const PipeScene&>(), py::arg("scene"))
      .def(
          "query",
          [](const ContactQuery& q, const py::handle& T_world_outer, const py::handle& T_world_inner,
             const ContactRequest& request) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Isometry3d inner = ToPose(T_world_inner, "T_world_inner");
            ContactResult result;
            {
              py::gil_scoped_release release;
              q.Query(outer, inner, request, &result);
            }
            return result;
          },
          py::arg("T_world_outer"), py::arg("T_world_inner"), py::arg_v("request", ContactRequest(), "ContactRequest()"),
          "Contacts between the pipes posed by 4x4 rigid transforms (frames O and I in the world).");
}

}  // namespace hapticsim::bindings
