// A thin extern "C" layer over the few Box2D 2.4.1 calls the walker needs.
//
// No walker logic lives here: bodies, fixtures, joints, a world step, a closest-hit ray
// cast filtered by category bits, and contact begin/end events forwarded to a callback
// with the two bodies' user tags. Every entry point catches C++ exceptions, so none
// crosses the C boundary; a failure is reported as a null pointer or a non-zero code.

#include <box2d/box2d.h>

#include <cstdint>
#include <new>

extern "C" {
typedef void (*b2s_contact_fn)(void* ctx, int begin, uintptr_t tag_a, uintptr_t tag_b);
}

namespace {

class Listener final : public b2ContactListener {
public:
    b2s_contact_fn fn = nullptr;
    void* ctx = nullptr;

    void BeginContact(b2Contact* contact) override { report(contact, 1); }
    void EndContact(b2Contact* contact) override { report(contact, 0); }

private:
    void report(b2Contact* contact, int begin) {
        if (fn == nullptr) {
            return;
        }
        uintptr_t a = contact->GetFixtureA()->GetBody()->GetUserData().pointer;
        uintptr_t b = contact->GetFixtureB()->GetBody()->GetUserData().pointer;
        fn(ctx, begin, a, b);
    }
};

// Keeps the last fixture Box2D reports whose category bits match the mask, and clips the
// ray there; Box2D then only reports closer hits, so the last one is the closest.
class ClosestHit final : public b2RayCastCallback {
public:
    uint16_t mask = 0xFFFF;
    float fraction = 1.0f;

    float ReportFixture(b2Fixture* fixture, const b2Vec2&, const b2Vec2&, float f) override {
        if ((fixture->GetFilterData().categoryBits & mask) == 0) {
            return -1.0f;
        }
        fraction = f;
        return f;
    }
};

}  // namespace

struct b2s_world {
    b2World world;
    Listener listener;

    explicit b2s_world(const b2Vec2& gravity) : world(gravity) {}
};

extern "C" {

b2s_world* b2s_world_new(float gx, float gy, int allow_sleep, b2s_contact_fn fn, void* ctx) {
    try {
        b2s_world* w = new b2s_world(b2Vec2(gx, gy));
        w->world.SetAllowSleeping(allow_sleep != 0);
        w->listener.fn = fn;
        w->listener.ctx = ctx;
        w->world.SetContactListener(&w->listener);
        return w;
    } catch (...) {
        return nullptr;
    }
}

void b2s_world_free(b2s_world* w) {
    if (w == nullptr) {
        return;
    }
    // No callback may run while the world tears itself down.
    w->world.SetContactListener(nullptr);
    w->listener.fn = nullptr;
    delete w;
}

void b2s_world_step(b2s_world* w, float dt, int velocity_iterations, int position_iterations) {
    w->world.Step(dt, velocity_iterations, position_iterations);
}

// Closest hit along p1 -> p2 among fixtures with (categoryBits & mask) != 0, as a
// fraction of the segment; 1 when nothing is hit.
float b2s_world_ray_cast_closest(b2s_world* w, float x1, float y1, float x2, float y2,
                                 uint16_t mask) {
    ClosestHit cb;
    cb.mask = mask;
    w->world.RayCast(&cb, b2Vec2(x1, y1), b2Vec2(x2, y2));
    return cb.fraction;
}

// kind: 0 static, 1 kinematic, 2 dynamic.
b2Body* b2s_body_new(b2s_world* w, int kind, float x, float y, float angle, uintptr_t tag) {
    try {
        b2BodyDef def;
        def.type = kind == 2 ? b2_dynamicBody : (kind == 1 ? b2_kinematicBody : b2_staticBody);
        def.position.Set(x, y);
        def.angle = angle;
        def.userData.pointer = tag;
        return w->world.CreateBody(&def);
    } catch (...) {
        return nullptr;
    }
}

static int add_fixture(b2Body* body, const b2Shape* shape, float density, float friction,
                       float restitution, uint16_t category, uint16_t mask) {
    try {
        b2FixtureDef def;
        def.shape = shape;
        def.density = density;
        def.friction = friction;
        def.restitution = restitution;
        def.filter.categoryBits = category;
        def.filter.maskBits = mask;
        return body->CreateFixture(&def) == nullptr ? 1 : 0;
    } catch (...) {
        return 1;
    }
}

// A convex polygon from n (x, y) pairs, 3 <= n <= b2_maxPolygonVertices (checked by the
// caller as well). Returns 0 on success.
int b2s_body_add_polygon(b2Body* body, const float* xy, int n, float density, float friction,
                         float restitution, uint16_t category, uint16_t mask) {
    if (n < 3 || n > b2_maxPolygonVertices) {
        return 2;
    }
    b2Vec2 points[b2_maxPolygonVertices];
    for (int i = 0; i < n; ++i) {
        points[i].Set(xy[2 * i], xy[2 * i + 1]);
    }
    b2PolygonShape shape;
    shape.Set(points, n);
    return add_fixture(body, &shape, density, friction, restitution, category, mask);
}

int b2s_body_add_box(b2Body* body, float hx, float hy, float density, float friction,
                     float restitution, uint16_t category, uint16_t mask) {
    b2PolygonShape shape;
    shape.SetAsBox(hx, hy);
    return add_fixture(body, &shape, density, friction, restitution, category, mask);
}

// A two-sided edge (Box2D 2.3's b2EdgeShape::Set).
int b2s_body_add_edge(b2Body* body, float x1, float y1, float x2, float y2, float friction,
                      uint16_t category, uint16_t mask) {
    b2EdgeShape shape;
    shape.SetTwoSided(b2Vec2(x1, y1), b2Vec2(x2, y2));
    return add_fixture(body, &shape, 0.0f, friction, 0.0f, category, mask);
}

// out: x, y (body origin), angle, vx, vy (centre-of-mass velocity), angular velocity.
void b2s_body_state(const b2Body* body, float* out) {
    const b2Vec2& p = body->GetPosition();
    const b2Vec2& v = body->GetLinearVelocity();
    out[0] = p.x;
    out[1] = p.y;
    out[2] = body->GetAngle();
    out[3] = v.x;
    out[4] = v.y;
    out[5] = body->GetAngularVelocity();
}

// out: mass, rotational inertia about the body origin (b2Body::GetInertia), local centre
// of mass x, y.
void b2s_body_mass(const b2Body* body, float* out) {
    const b2Vec2& c = body->GetLocalCenter();
    out[0] = body->GetMass();
    out[1] = body->GetInertia();
    out[2] = c.x;
    out[3] = c.y;
}

void b2s_body_apply_force_to_center(b2Body* body, float fx, float fy, int wake) {
    body->ApplyForceToCenter(b2Vec2(fx, fy), wake != 0);
}

int b2s_body_is_awake(const b2Body* body) { return body->IsAwake() ? 1 : 0; }

void b2s_body_set_awake(b2Body* body, int awake) { body->SetAwake(awake != 0); }

b2RevoluteJoint* b2s_revolute_new(b2s_world* w, b2Body* a, b2Body* b, float ax, float ay,
                                  float bx, float by, float reference_angle, int enable_motor,
                                  float motor_speed, float max_motor_torque, int enable_limit,
                                  float lower, float upper) {
    try {
        b2RevoluteJointDef def;
        def.bodyA = a;
        def.bodyB = b;
        def.localAnchorA.Set(ax, ay);
        def.localAnchorB.Set(bx, by);
        def.referenceAngle = reference_angle;
        def.enableMotor = enable_motor != 0;
        def.motorSpeed = motor_speed;
        def.maxMotorTorque = max_motor_torque;
        def.enableLimit = enable_limit != 0;
        def.lowerAngle = lower;
        def.upperAngle = upper;
        def.collideConnected = false;
        return static_cast<b2RevoluteJoint*>(w->world.CreateJoint(&def));
    } catch (...) {
        return nullptr;
    }
}

void b2s_revolute_set_motor(b2RevoluteJoint* j, float speed, float max_torque) {
    j->SetMotorSpeed(speed);
    j->SetMaxMotorTorque(max_torque);
}

void b2s_revolute_enable_limit(b2RevoluteJoint* j, int enable) { j->EnableLimit(enable != 0); }

float b2s_revolute_angle(const b2RevoluteJoint* j) { return j->GetJointAngle(); }

float b2s_revolute_speed(const b2RevoluteJoint* j) { return j->GetJointSpeed(); }

// Box2D fills its contact-function table lazily, the first time two fixtures meet, with
// no lock. One small collision on one thread fills it; call this once before any other
// thread steps a world. Returns 0 when a contact was made.
int b2s_init_contact_tables(void) {
    try {
        b2World world(b2Vec2(0.0f, -10.0f));
        b2BodyDef ground_def;
        b2Body* ground = world.CreateBody(&ground_def);
        b2EdgeShape edge;
        edge.SetTwoSided(b2Vec2(-1.0f, 0.0f), b2Vec2(1.0f, 0.0f));
        ground->CreateFixture(&edge, 0.0f);
        b2BodyDef box_def;
        box_def.type = b2_dynamicBody;
        box_def.position.Set(0.0f, 0.05f);
        b2Body* box = world.CreateBody(&box_def);
        b2PolygonShape shape;
        shape.SetAsBox(0.1f, 0.1f);
        box->CreateFixture(&shape, 1.0f);
        world.Step(1.0f / 60.0f, 8, 3);
        return world.GetContactCount() > 0 ? 0 : 1;
    } catch (...) {
        return 1;
    }
}

}  // extern "C"
