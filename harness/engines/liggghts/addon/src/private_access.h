/* attrition-kit LIGGGHTS add-on: reaching a private data member of a LIGGGHTS class.

   Copyright (C) the attrition-kit authors. GPL-2.0-or-later, see ../COPYING.

   LIGGGHTS 3.8 has no run-time hook for two things the add-on needs (a fix style,
   a text-valued contact setting), only private tables. An explicit template
   instantiation may name a private member ([temp.explicit]), so this takes a
   pointer to one in standard C++ (no `#define private public`, which would change
   the rules of every header included under it).

   Use: struct Tag { typedef T Class::*type; };
        template struct PrivateAccess<Tag, &Class::member>;
        object.*PrivateMember<Tag>::pointer()                                     */

#ifndef ATTRITION_KIT_PRIVATE_ACCESS_H
#define ATTRITION_KIT_PRIVATE_ACCESS_H

// global namespace: an explicit instantiation must stand in a namespace enclosing
// the template's, and the global one encloses every place that uses it
template<typename Tag>
struct PrivateMember {
  static typename Tag::type & pointer() { static typename Tag::type p = 0; return p; }
};

template<typename Tag, typename Tag::type M>
struct PrivateAccess {
  PrivateAccess() { PrivateMember<Tag>::pointer() = M; }
  static PrivateAccess instance;
};
template<typename Tag, typename Tag::type M> PrivateAccess<Tag, M> PrivateAccess<Tag, M>::instance;

#endif
